"""The commands on the native core alone: info, demo."""

from __future__ import annotations

import argparse
import os

from .common import EXIT_OK, Runner


def add_info(subparsers) -> Runner:
    subparsers.add_parser("info", help="print what the native core has loaded (BLAS, threads, bfloat16)")
    return _run_info


def _run_info(args: argparse.Namespace) -> int:
    from .. import __version__, runtime

    blas = runtime.loaded_blas()
    print(f"flowmotion {__version__}, LibTorch {runtime.torch_version()}")
    print(f"BLAS: {blas['kind']} ({blas['library'] or 'not found'})")
    print(f"threads: {runtime.threads()}")
    print("bfloat16: " + ("native (AVX512-BF16 or AMX-BF16)" if runtime.native_bfloat16()
                          else "emulated (slower than float32 on this CPU)"))
    return EXIT_OK


def add_demo(subparsers) -> Runner:
    parser = subparsers.add_parser(
        "demo", help="run the motion core end to end on the reference clip (BVH, EXR, NPY files)")
    parser.add_argument("--out", default="demo", help="folder that receives the files (default: demo)")
    parser.add_argument("--reference", default=os.environ.get("FLOWMOTION_REFERENCE_DATA"),
                        help="HumanML3D reference folder (default: $FLOWMOTION_REFERENCE_DATA)")
    return _run_demo


def _run_demo(args: argparse.Namespace) -> int:
    from ..demo import run_reference_demo

    if not args.reference:
        raise ValueError("no reference data: pass --reference DIR or set FLOWMOTION_REFERENCE_DATA")
    report = run_reference_demo(args.reference, args.out)
    print(report.format())
    return EXIT_OK
