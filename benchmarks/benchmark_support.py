"""What the benchmarks that compare generation settings share: how far apart their motions lie, and
the line that says what the machine was doing."""

import os

import numpy as np


def mean_joint_distance_cm(firsts, seconds) -> float:
    """Centimetres between the joints of motions paired in order ([F, J, 3] metres each): the mean
    over frames and joints of each pair, averaged over the pairs."""
    return 100.0 * float(np.mean([np.linalg.norm(a - b, axis=-1).mean() for a, b in zip(firsts, seconds, strict=True)]))


def machine_line(threads: int) -> str:
    """'threads N, load average L on C cores': the figures depend on what else ran."""
    return f"threads {threads}, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores"
