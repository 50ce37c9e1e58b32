"""FlowMotion: text-driven 3D human motion generation (target-predictive conditional flow matching).

The heavy lifting happens in the C++ core (``flowmotion._native``); this package holds thin, typed
wrappers with argument checks: ``features`` (HumanML3D feature format), ``io`` (NPY, BVH, EXR files),
``corpus`` (the procedural corpus), ``evaluation`` (the text-to-motion evaluation protocol), ``cli``
(the command line) and ``runtime`` (BLAS and threads).
"""

from __future__ import annotations

from . import runtime
from ._native_loader import load_native

__version__ = load_native().__version__
FormatError = load_native().FormatError

runtime.configure_from_environment()
runtime.warn_if_reference_blas()

from . import corpus, features, io, skeletons  # noqa: E402  (after the runtime is configured)
from .generate import Generator, Motion, PromptWarning, split_into_clauses, split_simultaneous  # noqa: E402
from .train import CancelToken, export_checkpoint, fit_lengths, train  # noqa: E402
from .evaluation import Evaluator, train_evaluator  # noqa: E402

__all__ = ["CancelToken", "Evaluator", "FormatError", "export_checkpoint", "fit_lengths", "Generator", "Motion",
           "PromptWarning", "split_into_clauses", "split_simultaneous",
           "corpus", "features", "io", "runtime", "skeletons", "train",
           "train_evaluator", "__version__"]
