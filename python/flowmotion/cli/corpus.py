"""The corpus commands: synth, corpus-stats, import-bvh."""

from __future__ import annotations

import argparse
import os

from .common import EXIT_FAILURE, EXIT_OK, Runner


def add_synth(subparsers) -> Runner:
    parser = subparsers.add_parser(
        "synth", help="write a procedural text-labelled motion corpus in HumanML3D's layout")
    parser.add_argument("--clips", type=int, default=1000, help="number of clips (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    parser.add_argument("--threads", type=int, default=2, help="worker threads (default 2)")
    parser.add_argument("--repertoire", type=int, default=None,
                        help="the action families and phrasings to draw from: 1 (the default) is the shipped "
                        "model's, 2 adds stepping in place, stillness said with negation, gestures, sport swings, "
                        "kneeling, lying down, stairs and dance (docs/limits.md)")
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    return _run_synth


def _run_synth(args: argparse.Namespace) -> int:
    from .. import corpus

    repertoire = corpus.DEFAULT_REPERTOIRE if args.repertoire is None else args.repertoire
    summary = corpus.synthesize(args.out, clips=args.clips, seed=args.seed, threads=args.threads,
                                repertoire=repertoire)
    counts = summary["actions_by_family"]
    print(f"wrote {summary['clips']} clips ({summary['frames']} frames) to {args.out} in "
          f"{summary['seconds']:.1f} s ({summary['clips'] / max(summary['seconds'], 1e-9):.0f} clips/s); "
          f"train {summary['train']}, val {summary['val']}, test {summary['test']}")
    names = corpus.families(repertoire)
    per_family = ", ".join(f"{name} {counts.get(name, 0)}" for name in names)
    print(f"repertoire {repertoire}: {len(counts)} of {len(names)} families drawn, "
          f"{sum(counts.values())} actions: {per_family}")
    return EXIT_OK


def add_corpus_stats(subparsers) -> Runner:
    from ..corpus import JITTER_RATIO_RANGE

    low, high = JITTER_RATIO_RANGE
    parser = subparsers.add_parser(
        "corpus-stats", help="plausibility report of a HumanML3D-layout directory")
    parser.add_argument("data_dir", help="directory holding new_joints/")
    parser.add_argument("--fps", type=float, default=20.0, help="frame rate (default 20)")
    parser.add_argument("--reference", help="a second directory (e.g. converted real motion "
                        f"capture) whose jitter the corpus must stay within {low:g} to {high:g} times of")
    return _run_corpus_stats


def _run_corpus_stats(args: argparse.Namespace) -> int:
    from .. import corpus

    report = corpus.corpus_stats(args.data_dir, fps=args.fps)
    rows = [
        ("clips", f"{report['clips']}", ""),
        ("frames", f"{report['frames']}", ""),
        ("clips with NaN", f"{report['clips_with_nan']}", "0"),
        ("max floor penetration", f"{report['max_floor_penetration'] * 100:.2f} cm",
         f"<= {corpus.MAX_FLOOR_PENETRATION * 100:g} cm"),
        (f"frames below floor > {corpus.MAX_FLOOR_PENETRATION * 100:g} cm",
         f"{report['frames_below_floor'] * 100:.3f} %", ""),
        ("stance phases", f"{report['stance_phases']}", ""),
        ("stance slide mean", f"{report['slide_mean'] * 100:.2f} cm", f"< {corpus.MAX_SLIDE_MEAN * 100:g} cm"),
        ("stance slide 95th percentile", f"{report['slide_p95'] * 100:.2f} cm", ""),
        ("stance slide max", f"{report['slide_max'] * 100:.2f} cm", ""),
        (f"stance phases sliding > {corpus.MAX_SLIDE_MEAN * 100:g} cm",
         f"{report['slides_over_tolerance'] * 100:.2f} %", ""),
        ("frames beyond joint limits", f"{report['frames_beyond_limits'] * 100:.3f} %", ""),
        ("jitter", f"{report['jitter']:.1f} m/s^3", ""),
    ]
    reference = corpus.corpus_stats(args.reference, fps=args.fps) if args.reference else None
    if reference is not None:
        low, high = corpus.JITTER_RATIO_RANGE
        rows.append(("reference jitter", f"{reference['jitter']:.1f} m/s^3", ""))
        rows.append(("jitter / reference", f"{corpus.jitter_ratio(report, reference):.2f}", f"{low:g} .. {high:g}"))
    failures = corpus.plausibility_failures(report, reference)
    width = max(len(name) for name, _, _ in rows)
    print(f"plausibility of {args.data_dir}")
    for name, value, bar in rows:
        print(f"  {name:<{width}}  {value:>14}  {bar}")
    print("result: " + ("FAIL: " + "; ".join(failures) if failures else "pass"))
    return EXIT_FAILURE if failures else EXIT_OK


def add_import_bvh(subparsers) -> Runner:
    parser = subparsers.add_parser(
        "import-bvh", help="convert BVH motion capture into a HumanML3D-layout directory")
    parser.add_argument("files", nargs="+", help="BVH files")
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    parser.add_argument("--mapping", help="joint mapping: a preset (cmu, mixamo, biovision) or a "
                        "mapping file; detected from the joint names when omitted")
    parser.add_argument("--fps", type=float, default=20.0, help="output frame rate (default 20)")
    texts = parser.add_mutually_exclusive_group()
    texts.add_argument("--captions", help="text file: one caption a line, for every imported take")
    texts.add_argument("--segments", help="text file: `START END caption` a line (seconds), cutting "
                       "the one input take into several clips")
    return _run_import_bvh


def _read_lines(path: str) -> list[str]:
    with open(path, encoding="utf-8") as f:
        return [line.strip() for line in f if line.strip() and not line.lstrip().startswith("#")]


def _run_import_bvh(args: argparse.Namespace) -> int:
    from .. import corpus

    captions = _read_lines(args.captions) if args.captions else []
    segments = []
    if args.segments:
        if len(args.files) != 1:
            raise ValueError("--segments cuts one take: give exactly one BVH file")
        for number, line in enumerate(_read_lines(args.segments), 1):
            parts = line.split(maxsplit=2)
            try:
                start, end = float(parts[0]), float(parts[1])
            except (ValueError, IndexError):
                raise ValueError(f"{args.segments}:{number}: expected `START END caption`") from None
            if len(parts) < 3 or not 0 <= start < end:
                raise ValueError(f"{args.segments}:{number}: expected `START END caption` with "
                                 "0 <= START < END")
            segments.append((start, end, parts[2]))
    clips = []  # every take read and cut before anything is written
    for path in args.files:
        joints, mapping = corpus.import_bvh(path, mapping=args.mapping, fps=args.fps)
        stem = os.path.splitext(os.path.basename(path))[0]
        pieces = [(stem, joints, captions)]
        if segments:
            pieces = []
            for k, (start, end, caption) in enumerate(segments):
                first, last = int(round(start * args.fps)), min(int(round(end * args.fps)), len(joints) - 1)
                if last - first < 1:
                    raise ValueError(f"{args.segments}: segment {k + 1} ({start}-{end} s) lies outside "
                                     f"the {len(joints) / args.fps:.1f} s take")
                pieces.append((f"{stem}_{k:02d}", joints[first:last + 1], [caption]))
        clips += pieces
        print(f"{path}: mapping {mapping}, {len(joints)} frames at {args.fps:g} fps -> "
              f"{len(pieces)} clip(s)")
    corpus.write_clips(args.out, clips)
    return EXIT_OK
