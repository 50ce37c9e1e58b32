"""Argument checks shared by the package's wrappers: each raises TypeError or ValueError naming the
argument, so a caller sees what to change."""

from __future__ import annotations

import math
import os
from typing import Optional, Sequence

import numpy as np


def float_array(value, name: str) -> np.ndarray:
    """`value` as a C-ordered float32 array; TypeError naming `name` when it is not real numbers."""
    if value is None or isinstance(value, (str, bytes, dict)):
        raise TypeError(f"{name} must be an array of numbers, got {type(value).__name__}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as error:  # ragged nested lists
        raise TypeError(f"{name} must be a rectangular array of numbers: {error}") from None
    if array.dtype.kind not in "fiu":
        raise TypeError(f"{name} must hold real numbers, got dtype {array.dtype}")
    return np.ascontiguousarray(array, dtype=np.float32)


def frames_array(value, name: str, trailing: Sequence[Optional[int]]) -> np.ndarray:
    """float32 `value` checked to be finite with shape (frames, *trailing), frames >= 1; a trailing
    None allows any size."""
    array = float_array(value, name)
    expected = "(frames, " + ", ".join("N" if t is None else str(t) for t in trailing) + ")"
    if array.ndim != 1 + len(trailing) or any(
            t is not None and s != t for s, t in zip(array.shape[1:], trailing)):
        raise ValueError(f"{name} must have shape {expected}, got {array.shape}")
    if array.shape[0] < 1:
        raise ValueError(f"{name} must hold at least one frame, got {array.shape[0]}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} holds NaN or infinite values")
    return array


def skeleton_name(skeleton) -> str:
    if not isinstance(skeleton, str):
        raise TypeError(f"skeleton must be a skeleton name (str), got {type(skeleton).__name__}")
    return skeleton


def file_path(path, name: str = "path") -> str:
    """A non-empty str path from a str or os.PathLike."""
    if isinstance(path, (str, os.PathLike)):
        value = os.fspath(path)
        if isinstance(value, str):
            if not value:
                raise ValueError(f"{name} must not be empty")
            return value
    raise TypeError(f"{name} must be a str or os.PathLike naming a file, got {type(path).__name__}")


def positive_number(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {type(value).__name__}")
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{name} must be a positive number, got {value}")
    return float(value)


def typed_options(options: dict, int_names: Sequence[str], float_names: Sequence[str], function: str) -> dict:
    """Keyword options checked by name: ints stay ints, numbers become floats; TypeError naming the
    option for a wrong type, and for a name that is neither (as Python says it for `function`)."""
    checked = {}
    for name, value in options.items():
        if name in int_names:
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"{name} must be an int, got {type(value).__name__}")
        elif name in float_names:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise TypeError(f"{name} must be a number, got {type(value).__name__}")
            value = float(value)
        else:
            raise TypeError(f"{function}() got an unexpected keyword argument {name!r}")
        checked[name] = value
    return checked
