"""How long generation takes on this machine (pure Python and numpy; no bpy): a short record of the
runs measured here, and the expected time of a new run from it, by its solver steps, motions, frames
and clauses.

A run's time is fitted as seconds = a * (steps * motions * frames) + b * (steps * motions * clauses):
a is the cost of a frame through one solver step, b what each clause adds to a step (a clause is a
sequence of its own in the network's batch). With runs of one shape only, b cannot be told apart
from a and the fit keeps a alone.
"""

from __future__ import annotations

import dataclasses
import json
import os
from typing import Optional

import numpy as np

# Runs kept: the latest ones, so that the estimate follows the machine as it is now.
KEPT_RUNS = 20


@dataclasses.dataclass(frozen=True)
class Run:
    seconds: float  # wall-clock time of the generation (the model's loading not counted)
    steps: int      # solver steps of every generator call the run made
    motions: int
    frames: int     # frames of each motion, at the generator's rate
    clauses: int

    def work(self) -> tuple:
        """(frame steps, clause steps) of the run."""
        return (self.steps * self.motions * self.frames, self.steps * self.motions * self.clauses)


class Timings:
    """The record of measured runs (oldest first)."""

    def __init__(self, runs=()):
        self.runs = list(runs)[-KEPT_RUNS:]

    @classmethod
    def load(cls, path: str) -> "Timings":
        """The record kept at path; an empty one when there is none or it cannot be read."""
        try:
            with open(path, encoding="utf-8") as handle:
                return cls(Run(**row) for row in json.load(handle)["runs"])
        except (OSError, ValueError, KeyError, TypeError):
            return cls()

    def save(self, path: str) -> None:
        os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
        with open(path, "w", encoding="utf-8") as handle:
            json.dump({"runs": [dataclasses.asdict(run) for run in self.runs]}, handle, indent=1)

    def add(self, run: Run) -> None:
        if run.seconds > 0.0 and run.steps > 0 and run.frames > 0:
            self.runs = (self.runs + [run])[-KEPT_RUNS:]

    def costs(self) -> Optional[tuple]:
        """(seconds a frame step, seconds a clause step) fitted to the runs; None without runs."""
        if not self.runs:
            return None
        work = np.array([run.work() for run in self.runs], dtype=np.float64)
        seconds = np.array([run.seconds for run in self.runs])
        if np.linalg.matrix_rank(work) == 2:
            fitted, *_ = np.linalg.lstsq(work, seconds, rcond=None)
            if np.all(fitted >= 0.0):
                return float(fitted[0]), float(fitted[1])
        return float(seconds.sum() / work[:, 0].sum()), 0.0

    def estimate(self, *, steps: int, motions: int, frames: int, clauses: int) -> Optional[float]:
        """The expected seconds of a run; None before any run was measured."""
        costs = self.costs()
        if costs is None:
            return None
        frame_steps, clause_steps = Run(0.0, steps, motions, frames, clauses).work()
        return costs[0] * frame_steps + costs[1] * clause_steps
