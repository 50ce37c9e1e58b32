"""What the command groups share: exit codes, the runner type and the progress bar."""

from __future__ import annotations

import argparse
import sys
from typing import Callable

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2

Runner = Callable[[argparse.Namespace], int]


def progress_bar(label: str, done: int, total: int, extra: str = "") -> None:
    width = 30
    filled = width * done // max(total, 1)
    end = "\n" if done >= total else ""
    print(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {extra}", end=end, file=sys.stderr,
          flush=True)


def training_progress(p: dict) -> None:
    eta = f"loss {p['loss']:.4f}  {p['samples_per_second']:.1f} samples/s  ETA {p['eta_seconds']:.0f} s"
    progress_bar(p["phase"], p["step"], p["steps"], eta)
