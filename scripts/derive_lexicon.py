#!/usr/bin/env python3
"""Derives the tokenizer's lexicon (native/src/model/lexicon.tsv) from WordNet 3.0 and the vocabulary.

    /usr/bin/python3 scripts/derive_lexicon.py [--wordnet /usr/share/wordnet]
        [--checkpoint models/flowmotion-default.pt] [--out native/src/model/lexicon.tsv]

Needs Debian's wordnet-base (the database files) at build time only: the table is compiled into the
core, so neither the Python package nor the add-on reads WordNet at run time. The vocabulary is the
checkpoint's (the words of the corpus's captions). Rows, tab-separated (read by native/src/model/lexicon.cpp):
  word      <unknown word>  <vocabulary words it stands for, best first, '|' between>  <how>
  phrase    <words>         <words the corpus says it with, '|' between>              <how>
  opposite  <words>         <words of the opposite meaning>                           <how>
  unknown   <words>         (empty)                                                   <why they are not read>
A "word" row comes from WordNet: a synonym, a hyponym (troponym) one or two levels down, a verb that
entails, or a derivation of a target lemma's sense, in an allowed lexicographer file (motion, body,
contact, ...), from a sense the source lemma mostly has (its first senses), inflected like the source.
"unknown" rows are the real English words within spelling distance 2 of the vocabulary that no row
maps, and the vocabulary's own words: the tokenizer's typo correction must leave them alone ("wall" is
not a typo of "walks"; a model whose captions lack "does" must not read it as "down").
"""

import argparse
import collections
import itertools
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Vocabulary lemmas WordNet may map onto: the corpus's actions, manners, directions, subjects and body
# parts, each with the WordNet lexicographer files (lexnames(5WN)) of its senses near the corpus's
# motions. Function words, counts and the corpus's generic words are left out. A verb of KINDS also
# gathers its kinds: hyponyms (troponyms) of its senses and the verbs WordNet defines by it ("sprint:
# run very fast"); the others only their synonyms (the kinds of "move" or "turn" are every motion).
VERB_FILES = {29, 35, 38, 39, 42}  # verb.body, verb.contact, verb.motion, verb.perception, verb.stative
KINDS = """walk run jog jump hop squat kneel sit stand spin wave clap kick punch throw bow lunge stretch
           bend march stroll shuffle sway sidestep look""".split()
TARGETS = {("v", lemma): VERB_FILES for lemma in KINDS + """turn rotate pivot circle raise lift lower reach pick
                                                           step sprint leap crouch stop stay remain move rise
                                                           zigzag shift glance""".split()}
TARGETS.update({("n", lemma): {3, 18} for lemma in "person man woman human".split()})  # noun.Tops, noun.person
TARGETS.update({("n", lemma): {8} for lemma in "hand foot leg arm head knee fist".split()})  # noun.body
TARGETS.update({("n", "floor"): {6}, ("n", "ground"): {17}, ("n", "ball"): {6}, ("n", "jog"): {4}})
TARGETS.update({("a", lemma): {0, 44} for lemma in "fast slow still".split()})  # adj.all, adj.ppl
TARGETS.update({("r", lemma): {2} for lemma in """quickly slowly fast briskly leisurely lightly steadily slightly
                                                  idly forward backward sideways diagonally""".split()})
CORPUS_VERBS = "go get take put make come perform".split()  # the captions' verbs no other word stands for
TARGET_SENSES = 3  # a target's senses count among its first (most frequent) TARGET_SENSES
SENSES_KEPT = 2    # a source lemma's sense counts only among its first SENSES_KEPT
# Relations, by how far they stray from the target's meaning (lower wins where a lemma meets several).
RELATIONS = ["WordNet synonym", "WordNet hyponym", "WordNet definition", "WordNet entailment"]
SYNONYM, HYPONYM, DEFINITION, ENTAILS = range(len(RELATIONS))

# Reviewed by hand: WordNet's pairs that are nonsense for a body in motion (a sense far from the
# corpus's: "look" as "seem", "turn" as "become", "throw" as "shed skin"; or a word whose everyday
# meaning is another one).
EXCLUDED = set("""abode abscise admire appear seem attain autotomise autotomize became become boggle bombard
    brachiate capita caput centrifugate centrifuge char charwoman contemplate convolute convolve crank cull
    cursorily debouch defenestrate dent derail dislodge dribble dumb elope examine exfoliate exuviate molt moult
    slough extend flick fold frown glower gleam glint glisten glitter glow loom gloat gnarl go gone went groak
    hitch hove hurl hurtle incubate jettison keel kink lapidate lash levant luff motorbike motorcycle nutate
    overlook overtop pepper perforate placid tranquil silent promptly queue ramble replicate resile retroflex
    ricochet riff riffle thumb rim ride rode ridden roost serviceman slenderly slimly slop slosh splash splosh
    squish snowball stagnate startle stick stuck trickle trip vibrate whirligig shy careen spacewalk curl
    incurvate reshuffle twist trot stoop abode hove pad stamp swag flounder hump lam forth""".split())
# Reviewed by hand: words WordNet does not lead to (or leads elsewhere) that people write for the
# corpus's motions, with the target they stand for.
ADDED = {
    "stride": ("v", "walk"), "trot": ("v", "jog"), "hurl": ("v", "throw"), "toss": ("v", "throw"),
    "fling": ("v", "throw"), "applaud": ("v", "clap"), "jab": ("v", "punch"), "stoop": ("v", "bend"),
    "skip": ("v", "hop"), "guy": ("n", "man"), "boy": ("n", "man"), "lady": ("n", "woman"),
    "girl": ("n", "woman"), "pirouette": ("v", "spin"), "twirl": ("v", "spin"),
}
# Phrases the corpus says in another form (its captions' words, checked by the script).
PHRASES = [
    ("counter clockwise", "counterclockwise", "the corpus's spelling"),
    ("anti clockwise", "anticlockwise", "the corpus's spelling"),
    ("on the spot", "in place", "same meaning"),
    ("on one spot", "in place", "same meaning"),
    ("in one place", "in place", "same meaning"),
    ("in the same place", "in place", "same meaning"),
    ("on the same spot", "in place", "same meaning"),
    ("does not move", "stays still", "the corpus's stillness"),
    ("doesn t move", "stays still", "the corpus's stillness"),
    ("do not move", "stays still", "the corpus's stillness"),
    ("is not moving", "is staying still", "the corpus's stillness"),
    ("isn t moving", "is staying still", "the corpus's stillness"),
    ("not moving", "staying still", "the corpus's stillness"),
    ("without moving", "still", "the corpus's stillness"),
    ("stands motionless", "stands still", "the corpus's stillness"),
    ("keeps still", "stays still", "the corpus's stillness"),
    ("holds still", "stays still", "the corpus's stillness"),
    ("stays put", "stays still", "the corpus's stillness"),
    ("does nothing", "stays still", "the corpus's stillness"),
]
# Locomotion in place: the corpus has none, and read word by word the model travels (a jog "in place"
# went 14 m); its nearest still motion that steps is shifting from foot to foot.
IN_PLACE = "no stepping in place in the corpus"
for third_person, participle in [("walks", "walking"), ("runs", "running"), ("jogs", "jogging"),
                                 ("marches", "marching"), ("steps", "stepping"), ("sprints", "sprinting")]:
    for place in ("in place", "on the spot"):
        PHRASES += [(f"{third_person} {place}", "stands idly and shifts from foot to foot", IN_PLACE),
                    (f"{participle} {place}", "standing idly and shifting from foot to foot", IN_PLACE)]
# Opposite meaning classes the typo correction never crosses, with WordNet's antonyms of the
# vocabulary added by the script.
OPPOSITES = [
    ("with", "without"),
    ("left", "right"),
    ("clockwise", "counterclockwise anticlockwise"),
    ("forward forwards ahead", "backward backwards back"),
    ("in into inside", "out outside"),
    ("up upward upwards", "down downward downwards"),
    ("on onto", "off"),
    ("fast quickly briskly", "slow slowly leisurely"),
    ("before", "after"),
    ("raise raises raising", "lower lowers lowering"),
    ("sit sits sitting", "stand stands standing"),
    ("once", "twice"),
]
# Words WordNet does not hold (it has no function words) that the typo correction must leave alone,
# and why each is not read.
UNREAD = {
    "not": "negation is not in the repertoire",
    "never": "negation is not in the repertoire",
    "no": "negation is not in the repertoire",
    "doesn": "negation is not in the repertoire",
    "isn": "negation is not in the repertoire",
    "don": "negation is not in the repertoire",
    "without": "not in the repertoire",
    "within": "not in the repertoire",
    "toward": "not in the repertoire",
    "towards": "not in the repertoire",
    "upon": "not in the repertoire",
    "onto": "not in the repertoire",
    "inside": "not in the repertoire",
    "outside": "not in the repertoire",
    "she": "not in the repertoire",
    "he": "not in the repertoire",
    "they": "not in the repertoire",
    "its": "not in the repertoire",
    "our": "not in the repertoire",
    "your": "not in the repertoire",
    "has": "not in the repertoire",
    "was": "not in the repertoire",
    "are": "not in the repertoire",
    "be": "not in the repertoire",
}
UNREAD_PER_ROW = 12
SPELLING_RADIUS = 2  # words this close to a vocabulary word by spelling are listed as unknown or mapped


class WordNet:
    """The WordNet 3.0 database files (wndb(5WN)): synsets with their pointers, lemmas' senses in
    frequency order, and the morphological exception lists."""

    FILES = {"n": "noun", "v": "verb", "a": "adj", "r": "adv"}

    def __init__(self, directory: Path):
        self.synsets = {}  # (pos, offset) -> (lexfile, [lemma], [(symbol, (pos, offset), source, target)])
        self.glosses = {}  # (pos, offset) -> definition
        self.senses = {}   # (pos, lemma) -> [offset], most frequent first
        self.tagged = {}   # (pos, lemma) -> how often its senses are tagged in WordNet's sense-tagged texts
        self.exceptions = collections.defaultdict(set)  # (pos, lemma) -> its irregular forms
        for pos, name in self.FILES.items():
            for line in (directory / f"data.{name}").read_text(encoding="latin-1").splitlines():
                if line.startswith("  "):
                    continue
                head, _, gloss = line.partition(" | ")
                fields = head.split()
                offset, lexfile, words = int(fields[0]), int(fields[1]), int(fields[3], 16)
                lemmas = [fields[4 + 2 * i].lower().split("(")[0] for i in range(words)]
                at = 4 + 2 * words
                pointers = []
                for i in range(int(fields[at])):
                    symbol, target, target_pos, where = fields[at + 1 + 4 * i: at + 5 + 4 * i]
                    pointers.append((symbol, ("a" if target_pos == "s" else target_pos, int(target)),
                                     int(where[:2], 16), int(where[2:], 16)))
                self.synsets[(pos, offset)] = (lexfile, lemmas, pointers)
                self.glosses[(pos, offset)] = gloss.split(";")[0].strip()
            for line in (directory / f"index.{name}").read_text(encoding="latin-1").splitlines():
                if line.startswith("  "):
                    continue
                fields = line.split()
                count, pointer_count = int(fields[2]), int(fields[3])
                self.senses[(pos, fields[0])] = [int(o) for o in fields[6 + pointer_count: 6 + pointer_count + count]]
                self.tagged[(pos, fields[0])] = int(fields[5 + pointer_count])
            for line in (directory / f"{name}.exc").read_text(encoding="latin-1").splitlines():
                form, *lemmas = line.split()
                for lemma in lemmas:
                    self.exceptions[(pos, lemma)].add(form)

    def lemmas(self, pos):
        return [lemma for (p, lemma) in self.senses if p == pos]


def regular_forms(lemma: str, pos: str) -> dict:
    """English inflections of a lemma by the regular rules: {'base', 's', 'ing', 'ed'} for a verb,
    {'base', 's'} for a noun, {'base'} otherwise."""
    forms = {"base": lemma}
    if pos not in ("v", "n"):
        return forms
    vowels = "aeiou"
    if lemma.endswith(("s", "x", "z", "ch", "sh")) or (pos == "v" and lemma.endswith("o")):
        forms["s"] = lemma + "es"
    elif len(lemma) > 1 and lemma.endswith("y") and lemma[-2] not in vowels:
        forms["s"] = lemma[:-1] + "ies"
    else:
        forms["s"] = lemma + "s"
    if pos == "n":
        return forms
    short_closed = (len(lemma) <= 4 and len(lemma) >= 3 and lemma[-1] not in vowels + "wxy"
                    and lemma[-2] in vowels and lemma[-3] not in vowels)
    if lemma.endswith("ie"):
        stem = lemma[:-2] + "y"
        forms["ing"], forms["ed"] = stem + "ing", lemma + "d"
    elif lemma.endswith("e") and not lemma.endswith(("ee", "ye", "oe")):
        forms["ing"], forms["ed"] = lemma[:-1] + "ing", lemma + "d"
    elif short_closed:
        forms["ing"], forms["ed"] = lemma + lemma[-1] + "ing", lemma + lemma[-1] + "ed"
    elif len(lemma) > 1 and lemma.endswith("y") and lemma[-2] not in vowels:
        forms["ing"], forms["ed"] = lemma + "ing", lemma[:-1] + "ied"
    else:
        forms["ing"], forms["ed"] = lemma + "ing", lemma + "ed"
    return forms


def forms_of(wordnet: WordNet, lemma: str, pos: str) -> dict:
    """A lemma's inflections, {form kind: [words]}: the regular ones, replaced by WordNet's irregular
    forms of the same kind where it lists some ("ran", "running")."""
    forms = {kind: [word] for kind, word in regular_forms(lemma, pos).items()}
    irregular = collections.defaultdict(list)
    for word in sorted(wordnet.exceptions.get((pos, lemma), ())):
        kind = "ing" if word.endswith("ing") else "s" if (word.endswith("s") and pos == "v") or pos == "n" else "ed"
        irregular[kind].append(word)
    forms.update(irregular)
    return forms


# A word of kind K (a source's inflection) is best read as the target's vocabulary word of these kinds.
READ_AS_KINDS = {"s": ["s", "base", "ing"], "ing": ["ing", "s", "base"], "ed": ["s", "base", "ing"],
                 "base": ["base", "s", "ing"]}


def damerau(a: str, b: str) -> int:
    """Edit distance with adjacent transpositions (optimal string alignment), as the tokenizer's."""
    previous2, previous = None, list(range(len(b) + 1))
    for i, ca in enumerate(a, 1):
        current = [i] + [0] * len(b)
        for j, cb in enumerate(b, 1):
            current[j] = min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (ca != cb))
            if i > 1 and j > 1 and ca == b[j - 2] and a[i - 2] == cb:
                current[j] = min(current[j], previous2[j - 2] + 1)
        previous2, previous = previous, current
    return previous[-1]


def deletions(word: str, depth: int) -> set:
    """The strings `word` becomes with up to `depth` letters deleted."""
    found, frontier = {word}, {word}
    for _ in range(depth):
        frontier = {w[:i] + w[i + 1:] for w in frontier for i in range(len(w))}
        found |= frontier
    return found


def dominant_part_of_speech(wordnet: WordNet, lemma: str, pos: str) -> bool:
    """Whether `lemma` is used mostly as this part of speech in WordNet's sense-tagged texts ("puddle"
    is a noun, "wade" a verb)."""
    own = wordnet.tagged.get((pos, lemma), 0)
    return all(wordnet.tagged.get((other, lemma), 0) <= own for other in wordnet.FILES if other != pos)


def vocabulary_forms(wordnet: WordNet, vocabulary: set) -> dict:
    """The targets' and the corpus's other verbs' vocabulary words, {(pos, lemma): {form kind: [words]}}
    ("runs", "running" for run), so that the forms the captions never use read as those they do
    ("ran" -> runs)."""
    found = {}
    for (pos, lemma) in list(TARGETS) + [("v", verb) for verb in CORPUS_VERBS]:
        known = {kind: [w for w in words if w in vocabulary] for kind, words in forms_of(wordnet, lemma, pos).items()}
        found[(pos, lemma)] = {kind: words for kind, words in known.items() if words}
    return found


def derive(wordnet: WordNet, vocabulary: set):
    # The vocabulary's words of each target lemma, by kind.
    target_words = vocabulary_forms(wordnet, vocabulary)
    for target, known in target_words.items():
        if not known:
            raise SystemExit(f"target {target} has no form in the vocabulary")
    vocabulary_lemmas = {lemma for (_, lemma) in target_words} | vocabulary

    best = {}  # (pos, lemma) -> (score, target or None where two targets tie, relation)

    def offer(pos, offset, relation, target, target_rank):
        for lemma in wordnet.synsets[(pos, offset)][1]:
            if lemma in vocabulary_lemmas or not lemma.isalpha() or not dominant_part_of_speech(wordnet, lemma, pos):
                continue
            senses = wordnet.senses.get((pos, lemma), [])
            if offset not in senses[:SENSES_KEPT]:
                continue
            score = (relation, senses.index(offset), target_rank)
            if (pos, lemma) not in best or score < best[(pos, lemma)][0]:
                best[(pos, lemma)] = (score, target, relation)
            elif score == best[(pos, lemma)][0] and best[(pos, lemma)][1] != target:
                best[(pos, lemma)] = (score, None, relation)

    entailed_by = collections.defaultdict(list)
    defined_by = collections.defaultdict(list)  # verb lemma -> the motion senses whose definition starts with it
    for (pos, offset), (lexfile, _, pointers) in wordnet.synsets.items():
        for symbol, other, _, _ in pointers:
            if symbol == "*":
                entailed_by[other].append(offset)
        if pos == "v" and lexfile in VERB_FILES:
            words = wordnet.glosses[(pos, offset)].split()
            if words:
                defined_by[words[1] if words[0] == "to" and len(words) > 1 else words[0]].append(offset)
    for target, files in TARGETS.items():
        pos, lemma = target
        for rank, offset in enumerate(wordnet.senses.get(target, [])[:TARGET_SENSES]):
            lexfile, _, pointers = wordnet.synsets[(pos, offset)]
            if lexfile not in files:
                continue
            offer(pos, offset, SYNONYM, target, rank)
            if lemma not in KINDS or pos != "v":
                continue
            for symbol, (other_pos, other), _, _ in pointers:
                if symbol == "~":
                    offer(other_pos, other, HYPONYM, target, rank)
            for other in entailed_by[(pos, offset)]:
                offer(pos, other, ENTAILS, target, rank)
        if lemma in KINDS and pos == "v":
            for offset in defined_by[lemma]:
                offer(pos, offset, DEFINITION, target, 0)

    entries = {}  # word -> (targets, how)
    for (pos, lemma), known in sorted(target_words.items()):
        add_entries(entries, wordnet, vocabulary, lemma, pos, known, "word form")
    for (pos, lemma), (score, target, relation) in sorted(best.items()):
        if target is None or lemma in EXCLUDED or (lemma, target[1]) in EXCLUDED:
            continue
        add_entries(entries, wordnet, vocabulary, lemma, pos, target_words[target], RELATIONS[relation], EXCLUDED)
    for lemma, target in ADDED.items():
        add_entries(entries, wordnet, vocabulary, lemma, target[0], target_words[target], "reviewed by hand")
    return entries


def add_entries(entries, wordnet, vocabulary, lemma, pos, known, how, excluded=frozenset()):
    """Rows for each inflection of `lemma` outside the vocabulary, read as the target's `known` words
    of the same kind (or the nearest kind), where no row reads it yet."""
    for kind, words in forms_of(wordnet, lemma, pos).items():
        targets = [w for k in READ_AS_KINDS[kind] for w in known.get(k, [])]
        for word in words:
            if word not in vocabulary and word not in entries and word not in excluded and targets:
                entries[word] = (targets, how)


def opposites(wordnet: WordNet, vocabulary: set):
    """The hand-listed opposite classes and WordNet's antonyms among the vocabulary's words."""
    pairs = [(a.split(), b.split(), "opposite meaning") for a, b in OPPOSITES]
    listed = {frozenset((x, y)) for a, b, _ in pairs for x in a for y in b}
    for (pos, lemma), offsets in sorted(wordnet.senses.items()):
        if lemma not in vocabulary:
            continue
        for offset in offsets:
            _, lemmas, pointers = wordnet.synsets[(pos, offset)]
            for symbol, other, source, target in pointers:
                if symbol != "!" or lemmas[source - 1] != lemma:
                    continue
                antonym = wordnet.synsets[other][1][target - 1]
                if antonym.isalpha() and frozenset((lemma, antonym)) not in listed:
                    listed.add(frozenset((lemma, antonym)))
                    pairs.append(([lemma], [antonym], "WordNet antonym"))
    return pairs


def real_words_near(wordnet: WordNet, vocabulary: set, read: set):
    """English words (WordNet's lemmas and their inflections) within SPELLING_RADIUS of a vocabulary
    word by spelling, outside the vocabulary and the words the lexicon reads."""
    near = collections.defaultdict(set)
    for word in vocabulary:
        for d in deletions(word, SPELLING_RADIUS):
            near[d].add(word)
    english = set()
    for pos in wordnet.FILES:
        for lemma in wordnet.lemmas(pos):
            if lemma.isalpha():
                for words in forms_of(wordnet, lemma, pos).values():
                    english.update(w for w in words if w.isalpha())
    found = set()
    for word in english - vocabulary - read:
        candidates = set(itertools.chain.from_iterable(near.get(d, ()) for d in deletions(word, SPELLING_RADIUS)))
        if any(damerau(word, c) <= SPELLING_RADIUS for c in candidates):
            found.add(word)
    return found


def read_vocabulary(checkpoint: Path) -> set:
    import torch

    words = torch.load(checkpoint, map_location="cpu")["vocabulary"]
    return set(words[2:])  # after <pad> and <unk>


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--wordnet", type=Path, default=Path("/usr/share/wordnet"))
    parser.add_argument("--checkpoint", type=Path, default=ROOT / "models" / "flowmotion-default.pt")
    parser.add_argument("--out", type=Path, default=ROOT / "native" / "src" / "model" / "lexicon.tsv")
    args = parser.parse_args()
    if not (args.wordnet / "data.verb").exists():
        raise SystemExit(f"no WordNet database in {args.wordnet}: apt-get install wordnet-base")
    wordnet = WordNet(args.wordnet)
    vocabulary = read_vocabulary(args.checkpoint)
    for source, target, _ in PHRASES:
        for alternative in target.split("|"):
            missing = [w for w in alternative.split() if w not in vocabulary]
            if missing:
                raise SystemExit(f"phrase {source!r}: {missing} not in the vocabulary")
    entries = derive(wordnet, vocabulary)
    pairs = opposites(wordnet, vocabulary)
    opposite_words = {w for a, b, _ in pairs for w in a + b}
    for word in list(entries):
        if word in opposite_words:
            del entries[word]  # an opposite class's word is read only as itself
    unread = dict(UNREAD)
    # The vocabulary's own words too: a model trained on other captions must not read them as typos.
    for word in sorted(real_words_near(wordnet, vocabulary, set(entries)) | opposite_words | vocabulary):
        unread.setdefault(word, "not in the repertoire")

    rows = ["# The tokenizer's lexicon (native/src/model/lexicon.cpp reads it, compiled into the core).",
            "# Made by scripts/derive_lexicon.py from WordNet 3.0 and the default model's vocabulary: edit the",
            "# script, not this file. Columns: kind, words, read as (alternatives split by '|'), how."]
    rows += [f"phrase\t{s}\t{t}\t{how}" for s, t, how in PHRASES]
    rows += [f"opposite\t{' '.join(a)}\t{' '.join(b)}\t{how}" for a, b, how in pairs]
    rows += [f"word\t{w}\t{'|'.join(t)}\t{how}" for w, (t, how) in sorted(entries.items())]
    by_reason = collections.defaultdict(list)
    for word, why in sorted(unread.items()):
        by_reason[why].append(word)
    for why, words in sorted(by_reason.items()):  # a row of up to UNREAD_PER_ROW words, for short lines
        rows += [f"unknown\t{' '.join(words[i:i + UNREAD_PER_ROW])}\t\t{why}"
                 for i in range(0, len(words), UNREAD_PER_ROW)]
    args.out.write_text("\n".join(rows) + "\n")
    kinds = collections.Counter(row.split("\t")[0] for row in rows if not row.startswith("#"))
    print(f"{args.out}: " + ", ".join(f"{n} {k}" for k, n in sorted(kinds.items())))


if __name__ == "__main__":
    main()
