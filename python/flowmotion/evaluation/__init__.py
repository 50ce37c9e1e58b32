"""Evaluation of text-to-motion generators: the literature's protocol and its pieces.

``metrics`` (FID, R-precision, MM-Dist, Diversity, MultiModality, FID-J, foot skating, floor
penetration, label accuracy; computed in the C++ core), ``evaluator`` (the text and motion encoders
whose embedding space the metrics measure), ``protocol`` (replications over a dataset split, one row
per checkpoint) and ``report`` (Markdown, JSON and plots of a protocol's result).
"""

from __future__ import annotations

from . import metrics
from .evaluator import Evaluator, train_evaluator
from .protocol import QUICK, REAL_ROW, Protocol, Variant, evaluate, save_json, variants_for, with_overrides
from .report import markdown_table, plot_fid_jitter, plot_sweep, sweep_subset, write_report

__all__ = ["Evaluator", "Protocol", "QUICK", "REAL_ROW", "Variant", "evaluate", "markdown_table", "metrics",
           "plot_fid_jitter", "plot_sweep", "save_json", "sweep_subset", "train_evaluator", "variants_for",
           "with_overrides", "write_report"]
