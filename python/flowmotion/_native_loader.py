"""Imports the compiled core with a message that says how to get it when it is missing."""

from __future__ import annotations

import importlib
import os

# LibTorch's OpenMP threads busy-wait between parallel regions by default. When the cores are shared
# (Blender's own threads, a second job, a build), a spinning thread holds the core its descheduled
# peer needs: text-encoder pre-training ran at 16 samples/s with the default policy and 64 with
# PASSIVE on this 2-core machine at load 8. libgomp reads the variable once, when it loads, so it is
# set before the core is imported; a value the user set is kept.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def load_native():
    try:
        return importlib.import_module("flowmotion._native")
    except ImportError as error:
        raise ImportError(
            "flowmotion's compiled module (flowmotion/_native*.so) could not be loaded: "
            f"{error}. Build it with `make build` in the repository (it builds against "
            "/usr/bin/python3), or install the package with "
            "`pip install --no-build-isolation .`."
        ) from error
