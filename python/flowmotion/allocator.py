"""Running long jobs under tcmalloc: with glibc's malloc, LibTorch's large training batches spend much
of their time in page faults (memory returned to the system and faulted back in every step).
Measured here: training the cpu preset at batch 64 ran at 12.1 samples/s with glibc, 18.1 with
tcmalloc. An allocator can only be chosen when a process starts, so the CLI re-executes itself with
LD_PRELOAD for its heavy commands."""

from __future__ import annotations

import glob
import os
import sys
from typing import Optional

DISABLE_VARIABLE = "FLOWMOTION_NO_TCMALLOC"
_LIBRARY_PATTERNS = ("/usr/lib/*-linux-gnu/libtcmalloc_minimal.so.4", "/usr/lib/libtcmalloc_minimal.so.4",
                     "/usr/lib64/libtcmalloc_minimal.so.4")


def tcmalloc_library() -> Optional[str]:
    """The path of libtcmalloc_minimal (Debian's libtcmalloc-minimal4), or None when not installed."""
    for pattern in _LIBRARY_PATTERNS:
        found = sorted(glob.glob(pattern))
        if found:
            return found[0]
    return None


def tcmalloc_loaded() -> bool:
    """Whether tcmalloc is mapped into this process."""
    try:
        with open("/proc/self/maps", encoding="utf-8") as maps:
            return any("libtcmalloc" in line for line in maps)
    except OSError:
        return False


def reexec_with_tcmalloc() -> None:
    """Replaces this process by the same command line with tcmalloc preloaded, when it is installed,
    not already loaded, and $FLOWMOTION_NO_TCMALLOC is not set; otherwise returns and nothing changes.
    Only for command-line entry points: never call it inside Blender, whose sys.executable is not
    the running program."""
    library = tcmalloc_library()
    if library is None or os.environ.get(DISABLE_VARIABLE) or tcmalloc_loaded():
        return
    environment = dict(os.environ)
    environment[DISABLE_VARIABLE] = "1"  # at most one re-execution, whatever happens to LD_PRELOAD
    environment["LD_PRELOAD"] = " ".join(filter(None, [library, environment.get("LD_PRELOAD", "")]))
    sys.stdout.flush()
    sys.stderr.flush()
    os.execve(sys.executable, [sys.executable] + sys.orig_argv[1:], environment)
