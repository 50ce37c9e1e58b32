"""Seeded random-mutation fuzzing of the input files parsed in Python: the command line's keyframes,
path and timeline files (JSON and CSV), and, run inside Blender, also the add-on's batch prompts
files (text and JSON). Each parser must accept a file or raise ValueError (a bad-input error naming the
file); any other exception is a bug, printed with the input that raised it.

    python3 scripts/fuzz_input_files.py --seconds 60 [--seed 0]
    blender -b --factory-startup --python scripts/fuzz_input_files.py -- --seconds 60

Mutations start from a valid file of each kind: byte edits (flip, insert, delete, repeat a span,
splice in a token such as `null`, `1e999`, `[[`), and, for JSON, edits of the parsed tree (a value
replaced by a value of another type, an entry removed or repeated), written back as JSON.
Prints a table: inputs run, inputs accepted, refused with ValueError, and unexpected exceptions.
"""

from __future__ import annotations

import argparse
import copy
import json
import os
import random
import sys
import tempfile
import time
import traceback
import types

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
for folder in ("python", "addon"):
    sys.path.insert(0, os.path.join(REPOSITORY, folder))

JOINT_NAMES = ["pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle",
               "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head",
               "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist"]
# What the keyframe reader asks of a generator: its joints' names and frame rate.
GENERATOR = types.SimpleNamespace(joint_names=JOINT_NAMES, fps=20.0)

TOKENS = [b"null", b"true", b"false", b"1e999", b"-1e999", b"NaN", b"Infinity", b"-0", b"0.5", b"-3", b"1e308",
          b"[", b"]", b"{", b"}", b"[[", b"]]", b",", b":", b'"', b'""', b"\\u0000", b"\xff\xfe", b"\n", b"|", b"#",
          b'"frame"', b'"time"', b'"joints"', b'"keys"', b'"fps"', b'"points"', b'"t"', b'"x"', b'"z"',
          b'"heading"', b'"prompt"', b'"seconds"', b'"seed"', b'"timeline"', b'"extend"', b'"keep_parts"',
          b'"pelvis"', b'"loop"', b"9" * 400]
JSON_VALUES = [None, True, False, 0, -1, 1.5, 1e308, -1e308, 10 ** 30, "", "x", "pelvis", [], {}, [1, 2],
               [[1, 2]], {"x": 1}, [None], "NaN", float("inf"), float("nan")]


def seed_files() -> dict:
    """{kind: (file name, valid contents)} of every kind of file this interpreter can parse."""
    pose = [[0.1 * j, 0.9, 0.0] for j in range(len(JOINT_NAMES))]
    seeds = {
        "keyframes.json": {"fps": 20, "keys": [{"frame": 0, "joints": pose},
                                               {"time": 2.0, "joints": {"left_wrist": [0.3, 1.2, 0.4]}}]},
        "path.json": {"points": [{"t": 0, "x": 0, "z": 0, "heading": 0}, {"t": 2, "x": 1, "z": 2, "heading": 45}]},
        "timeline.json": [{"prompt": "a person walks forward", "seconds": 3},
                          {"prompt": "a person sits", "seconds": 2}],
    }
    files = {name: json.dumps(value).encode() for name, value in seeds.items()}
    files["path.csv"] = b"t,x,z,heading\n0,0,0,0\n1,0.5,1,10\n2,1,2,20\n"
    files["timeline.csv"] = b"prompt,seconds\na person walks forward,3\n\"a person waves, then bows\",2\n"
    if "bpy" in sys.modules:
        files["prompts.txt"] = b"# a comment\na person walks | 3 | 7\na person jumps\n\na person waves | | 2\n"
        files["prompts.json"] = json.dumps([
            {"prompt": "a person walks forward", "seconds": 3, "loop": "CYCLE"},
            {"prompt": "a person jumps", "extend": 1.5},
            {"prompt": "a person waves", "keep_parts": ["lower_body"], "result_target": "NEW"},
            {"timeline": [["a person walks forward", 4], ["a person sits down", 3]]}]).encode()
    return files


def parsers() -> dict:
    """{file name: parser(path)} of the real readers."""
    from flowmotion.cli import generation

    readers = {"keyframes.json": lambda path: generation._read_keyframes(path, GENERATOR),
               "path.json": generation._read_path, "path.csv": generation._read_path,
               "timeline.json": generation._read_timeline, "timeline.csv": generation._read_timeline}
    if "bpy" in sys.modules:
        from flowmotion_blender import batch

        readers.update({"prompts.txt": batch.read_prompts, "prompts.json": batch.read_prompts})
    return readers


def mutate_bytes(data: bytes, rng: random.Random) -> bytes:
    out = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        choice = rng.randrange(5)
        at = rng.randrange(len(out) + 1)
        if choice == 0 and out:
            out[min(at, len(out) - 1)] ^= 1 << rng.randrange(8)
        elif choice == 1:
            out[at:at] = bytes([rng.randrange(256)])
        elif choice == 2:
            del out[at:at + rng.randint(1, 16)]
        elif choice == 3:
            out[at:at] = out[at:at + rng.randint(1, 32)] * rng.randint(1, 8)
        else:
            out[at:at] = rng.choice(TOKENS)
    return bytes(out)


def mutate_tree(value, rng: random.Random):
    """A copy of the JSON value with one node replaced, removed or repeated."""
    value = copy.deepcopy(value)
    containers = [(None, None)]

    def collect(node):
        if isinstance(node, dict):
            for key in node:
                containers.append((node, key))
                collect(node[key])
        elif isinstance(node, list):
            for i in range(len(node)):
                containers.append((node, i))
                collect(node[i])

    collect(value)
    parent, key = rng.choice(containers)
    if parent is None:
        return copy.deepcopy(rng.choice(JSON_VALUES))
    action = rng.randrange(3)
    if action == 0:
        parent[key] = copy.deepcopy(rng.choice(JSON_VALUES + [value]))
    elif action == 1:
        del parent[key]
    elif isinstance(parent, list):
        parent.insert(key, copy.deepcopy(parent[key]))
    else:
        parent[rng.choice(["frame", "time", "joints", "x", "t", "prompt", "seconds", "seed", key + "_"])] = \
            copy.deepcopy(parent[key])
    return value


def mutated(name: str, seed: bytes, rng: random.Random) -> bytes:
    if name.endswith(".json") and rng.random() < 0.5:
        tree = json.loads(seed)
        for _ in range(rng.randint(1, 3)):
            tree = mutate_tree(tree, rng)
        return json.dumps(tree, allow_nan=True).encode()
    return mutate_bytes(seed, rng)


def main(argv=None) -> int:
    if argv is None:
        argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="time to run, shared by the file kinds")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    seeds, readers = seed_files(), parsers()
    rng = random.Random(args.seed)
    counts = {name: {"inputs": 0, "accepted": 0, "refused": 0, "unexpected": 0} for name in seeds}
    failures = {}
    with tempfile.TemporaryDirectory() as folder:
        paths = {name: os.path.join(folder, name) for name in seeds}
        for name in seeds:  # the seeds themselves must parse
            with open(paths[name], "wb") as file:
                file.write(seeds[name])
            readers[name](paths[name])
        end = time.monotonic() + args.seconds
        while time.monotonic() < end:
            name = rng.choice(sorted(seeds))
            data = mutated(name, seeds[name], rng)
            with open(paths[name], "wb") as file:
                file.write(data)
            count = counts[name]
            count["inputs"] += 1
            try:
                readers[name](paths[name])
                count["accepted"] += 1
            except ValueError:
                count["refused"] += 1
            except Exception as error:  # noqa: BLE001 - every other exception is what this looks for
                count["unexpected"] += 1
                kind = f"{name}: {type(error).__name__}"
                if kind not in failures:
                    failures[kind] = (data, traceback.format_exc(limit=-3))
    print(f"{'file':<16}{'inputs':>10}{'accepted':>10}{'refused':>10}{'unexpected':>12}")
    for name, count in counts.items():
        print(f"{name:<16}{count['inputs']:>10}{count['accepted']:>10}{count['refused']:>10}{count['unexpected']:>12}")
    for kind, (data, trace) in failures.items():
        print(f"\n{kind}, first input: {data[:300]!r}\n{trace}")
    return 1 if failures else 0


if __name__ == "__main__":
    code = main()
    if "bpy" in sys.modules:
        sys.stdout.flush()
        os._exit(code)
    sys.exit(code)
