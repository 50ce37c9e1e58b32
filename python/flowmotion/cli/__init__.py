"""The `flowmotion` command line (the package's only argument parser).

Each sub-command is a pair in the module of its group: `add_NAME(subparsers)` declares its arguments and
returns its runner, `_run_NAME(args)`, which calls the package's API and returns the exit code. Exit
codes: 0 success, 1 failure while running, 2 bad usage or bad input.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from .common import EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK, Runner
from .core import add_demo, add_info
from .corpus import add_corpus_stats, add_import_bvh, add_synth
from .evaluation import add_eval, add_sweep, add_train_evaluator
from .generation import add_generate
from .training import add_export, add_fit_lengths, add_train

__all__ = ["EXIT_BAD_INPUT", "EXIT_FAILURE", "EXIT_OK", "build_parser", "main"]

# Commands whose large tensors make glibc's malloc slow: they re-execute under tcmalloc (allocator.py).
ALLOCATION_HEAVY_COMMANDS = frozenset({"train", "train-evaluator", "eval", "sweep"})


# Order is the order of `flowmotion --help`.
COMMANDS = (add_info, add_demo, add_synth, add_corpus_stats, add_import_bvh, add_train, add_export,
            add_fit_lengths, add_generate, add_train_evaluator, add_eval, add_sweep)


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, Runner]]:
    parser = argparse.ArgumentParser(prog="flowmotion", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    runners: dict[str, Runner] = {}
    for add in COMMANDS:
        before = set(subparsers.choices)
        runner = add(subparsers)
        (name,) = set(subparsers.choices) - before
        runners[name] = runner
    return parser, runners


def main(argv: Sequence[str] | None = None) -> int:
    parser, runners = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    if argv is None and args.command in ALLOCATION_HEAVY_COMMANDS:  # a real command line, not a caller's list
        from ..allocator import reexec_with_tcmalloc

        reexec_with_tcmalloc()
    try:
        return runners[args.command](args)
    except (ValueError, TypeError) as error:
        print(f"flowmotion {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:
        print(f"flowmotion {args.command}: error: {error}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"flowmotion {args.command}: interrupted", file=sys.stderr)
        return 130
