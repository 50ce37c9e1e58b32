"""Run-time facts and settings of the native core: BLAS in use, CPU threads, native bfloat16."""

from __future__ import annotations

import os
import warnings

from ._native_loader import load_native

_native = load_native()

THREADS_ENVIRONMENT_VARIABLE = "FLOWMOTION_THREADS"


class SlowBlasWarning(RuntimeWarning):
    """LibTorch is running on the reference BLAS, about 35 times slower than OpenBLAS."""


def loaded_blas() -> dict:
    """The BLAS shared object in this process: {'library': path, 'kind': 'openblas'|'reference'|...}."""
    return dict(_native.runtime.loaded_blas())


def set_threads(threads: int) -> None:
    """Sets the number of CPU threads the core uses; 0 means all cores."""
    if isinstance(threads, bool) or not isinstance(threads, int):
        raise TypeError(f"threads must be an int, got {type(threads).__name__}")
    _native.runtime.set_threads(threads)


def threads() -> int:
    """The number of CPU threads the core uses."""
    return _native.runtime.threads()


def native_bfloat16() -> bool:
    """Whether this CPU computes bfloat16 natively (AVX512-BF16 or AMX-BF16): there precision="bfloat16"
    is faster than float32; elsewhere LibTorch emulates it, which can be far slower."""
    return _native.runtime.native_bfloat16()


def torch_version() -> str:
    return _native.runtime.torch_version()


def warn_if_reference_blas() -> None:
    blas = loaded_blas()
    if blas["kind"] == "reference":
        warnings.warn(
            f"FlowMotion is running on the reference BLAS ({blas['library']}), about 35 times "
            "slower than OpenBLAS: install it with `apt-get install libopenblas0-openmp` "
            "(or run `make setup`).",
            SlowBlasWarning,
            stacklevel=3,
        )


def configure_from_environment() -> None:
    """Applies $FLOWMOTION_THREADS (default: all cores); LibTorch alone would use one thread."""
    value = os.environ.get(THREADS_ENVIRONMENT_VARIABLE, "0").strip() or "0"
    try:
        count = int(value)
    except ValueError:
        raise ValueError(
            f"{THREADS_ENVIRONMENT_VARIABLE} must be a whole number (0 = all cores), got {value!r}"
        ) from None
    set_threads(count)
