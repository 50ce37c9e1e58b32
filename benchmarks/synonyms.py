"""Benchmark: prompts in other words. For each action family, captions of the corpus's one-action test
clips are rewritten with every word that WordNet leads back to replaced by such a word from outside the
vocabulary ("a person walks forward quickly" as "a human ambles ahead rapidly"), taken from the
tokenizer's lexicon (native/src/model/lexicon.tsv, its rows read "WordNet ..."). A rewrite is kept
only where the model reads it as the caption itself (the same sentence embedding), and each rewrite
picks its words in a seeded draw. Both are generated with the same seed at the clip's own length; the
corpus's label checks (metrics.label_accuracy) are counted for each, family by family.

    PYTHONPATH=python /usr/bin/python3 benchmarks/synonyms.py --data CORPUS
        [--model models/flowmotion-default.pt] [--per-family 10] [--steps 10]

CORPUS: `flowmotion synth --clips 12000 --seed 0 --out CORPUS` (the default model's corpus).
"""

from __future__ import annotations

import argparse
import os
import random
import re
import warnings
from collections import defaultdict

import numpy as np

import flowmotion
from flowmotion import corpus
from flowmotion.evaluation import metrics

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LEXICON = os.path.join(REPOSITORY, "native", "src", "model", "lexicon.tsv")
SHUFFLE_SEED = 3
LETTERS = re.compile(r"[a-z]+")
WORD = re.compile(r"[a-z]+|[^a-z]+")  # words and what lies between them


def wordnet_sources(path: str) -> dict[str, list[str]]:
    """{vocabulary word: the words the lexicon reads as it by WordNet}, from its one-word rows."""
    sources = defaultdict(list)
    with open(path, encoding="utf-8") as file:
        for line in file:
            fields = line.rstrip("\n").split("\t")
            if line.startswith("#") or len(fields) != 4 or fields[0] != "word" or not fields[3].startswith("WordNet"):
                continue
            target = fields[2].split("|")[0]
            if " " not in target:
                sources[target].append(fields[1])
    return sources


def rewrites(caption: str, sources: dict[str, list[str]], rng: random.Random):
    """Rewrites of the caption, every word with sources replaced by one of them, in a seeded order
    of tries; and how many of its words were replaced."""
    pieces = WORD.findall(caption.lower())
    replaceable = [i for i, piece in enumerate(pieces) if piece in sources]
    for _ in range(8):
        out = list(pieces)
        for i in replaceable:
            out[i] = rng.choice(sources[pieces[i]])
        yield "".join(out), len(replaceable)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", required=True, help="the corpus (flowmotion synth), with labels/")
    parser.add_argument("--model", default=os.path.join(REPOSITORY, "models", "flowmotion-default.pt"))
    parser.add_argument("--per-family", type=int, default=10, help="test clips of each family")
    parser.add_argument("--steps", type=int, default=10)
    args = parser.parse_args()
    warnings.simplefilter("ignore")  # the rewrites' readings are checked by their embeddings below
    generator = flowmotion.Generator.load(args.model)
    sources = wordnet_sources(LEXICON)
    rng = random.Random(SHUFFLE_SEED)
    with open(os.path.join(args.data, "test.txt"), encoding="utf-8") as file:
        ids = file.read().split()
    rng.shuffle(ids)

    pairs = defaultdict(list)  # family: [(clip id, caption, rewrite, words replaced, words)]
    for clip_id in ids:
        labels = metrics.read_labels(os.path.join(args.data, "labels", clip_id + ".json"))
        family = labels["actions"][0]["family"]
        if len(labels["actions"]) != 1 or len(pairs[family]) == args.per_family:
            continue
        with open(os.path.join(args.data, "texts", clip_id + ".txt"), encoding="utf-8") as file:
            captions = [line.split("#")[0].strip() for line in file if line.strip()]
        for caption in captions:
            own = generator.text_embeddings(caption)
            found = next(((rewrite, replaced) for rewrite, replaced in rewrites(caption, sources, rng)
                          if replaced and np.array_equal(generator.text_embeddings(rewrite), own)), None)
            if found:
                pairs[family].append((clip_id, caption, found[0], found[1], len(LETTERS.findall(caption.lower()))))
                break

    print(f"{sum(map(len, pairs.values()))} test clips of one action, up to {args.per_family} a family, "
          f"{args.steps} steps, the sampler's defaults, each clip's own length")
    print("| family | clips | words replaced | example | corpus's words | other words | difference |")
    print("|---|---|---|---|---|---|---|")
    totals = np.zeros(4)
    for family in sorted(pairs):
        counts = np.zeros(4)  # passed, checks in the corpus's words; passed, checks in others
        for n, (clip_id, caption, rewrite, _, _) in enumerate(pairs[family]):
            labels = metrics.read_labels(os.path.join(args.data, "labels", clip_id + ".json"))
            seconds = labels["frames"] / generator.fps
            for k, prompt in enumerate((caption, rewrite)):
                motion = generator.generate(prompt, seconds=seconds, seed=n, steps=args.steps)[0]
                checks = metrics.label_accuracy([motion.joints], [labels])["checks"]
                counts[2 * k] += sum(c["passed"] for c in checks)
                counts[2 * k + 1] += len(checks)
        totals += counts
        replaced = sum(p[3] for p in pairs[family]) / sum(p[4] for p in pairs[family])
        scores = "no label checks | |"
        if counts[1]:
            own, other = counts[0] / counts[1], counts[2] / counts[3]
            scores = f"{own:.3f} | {other:.3f} | {other - own:+.3f}"
        print(f"| {family} | {len(pairs[family])} | {replaced:.0%} | \"{pairs[family][0][2]}\" | {scores} |")
    own, other = totals[0] / totals[1], totals[2] / totals[3]
    print(f"| all | {sum(map(len, pairs.values()))} | | | {own:.3f} | {other:.3f} | {other - own:+.3f} |")
    missing = [family for family in corpus.families() if family not in pairs]
    if missing:
        print("families without a rewrite read as their caption: " + ", ".join(missing))


if __name__ == "__main__":
    main()
