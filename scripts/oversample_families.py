#!/usr/bin/python3
"""Writes a view of a `flowmotion synth` corpus whose training list repeats some clips.

    scripts/oversample_families.py CORPUS OUT --families clap,hop --copies 3

OUT links every entry of CORPUS but `train.txt`, which it writes anew: a training clip whose labels
(labels/ID.json) hold an action of one of the families is listed COPIES times, every other clip once.
`flowmotion train OUT` then draws those clips COPIES times as often in every epoch; the validation and
test splits are CORPUS's own.
"""
import argparse
import json
import sys
from pathlib import Path


def clip_families(corpus: Path, clip_id: str) -> set:
    labels = json.loads((corpus / "labels" / f"{clip_id}.json").read_text())
    return {action["family"] for action in labels["actions"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("corpus", type=Path, help="a corpus written by flowmotion synth (with labels/)")
    parser.add_argument("out", type=Path, help="directory to write; must not exist")
    parser.add_argument("--families", required=True, help="comma-separated action families to repeat")
    parser.add_argument("--copies", type=int, required=True, help="times each of their clips is listed (>= 2)")
    args = parser.parse_args(argv)
    families = {f for f in args.families.split(",") if f}
    if args.copies < 2:
        parser.error("--copies must be at least 2")
    if not (args.corpus / "labels").is_dir():
        parser.error(f"{args.corpus}: no labels/ directory (only flowmotion synth's corpora carry labels)")
    if args.out.exists():
        parser.error(f"{args.out} exists")

    train_ids = [line.strip() for line in (args.corpus / "train.txt").read_text().splitlines() if line.strip()]
    seen = set()
    listed, repeated = [], 0
    for clip_id in train_ids:
        matched = clip_families(args.corpus, clip_id) & families
        seen |= matched
        copies = args.copies if matched else 1
        repeated += copies > 1
        listed += [clip_id] * copies
    unknown = families - seen
    if unknown:
        parser.error(f"no training clip has the families {', '.join(sorted(unknown))}")

    args.out.mkdir(parents=True)
    for entry in args.corpus.iterdir():
        if entry.name != "train.txt":
            (args.out / entry.name).symlink_to(entry.resolve())
    (args.out / "train.txt").write_text("\n".join(listed) + "\n")
    print(f"{args.out}: {len(train_ids)} training clips, {repeated} of them listed {args.copies} times "
          f"({len(listed)} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
