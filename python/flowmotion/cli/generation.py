"""The generate command.

`flowmotion generate` reads the files that direct a motion (Generator.generate's start, keyframes,
path, loop, layers and keep; generate_timeline) in the formats below, which its --help repeats.

Directing files (world coordinates: metres, Y up; a yaw or heading of 0 faces +Z, 90 degrees +X):
  --start FILE  .bvh of the checkpoint's skeleton with its joint names, as `generate` writes it
      (metres), .exr of joints as `generate` writes it, or .npy: a pose (22, 3), joints (K, 22, 3)
      or features (K, 263) (humanml3d's sizes), told apart by shape. Joints start the motion where
      they stand and facing the way they face; BVH and EXR files at another frame rate are
      resampled to the model's. Features are a motion to continue, placed at the origin as
      `generate` writes them. --start-frames N takes the file's last N frames (default: 4 of
      features or of joints; a single pose: that pose).
  --keyframes FILE  JSON: {"fps": 20, "keys": [KEY, ...]} ("fps", optional, is the rate the keys'
      frames count at; default the model's) or the list of keys alone. A KEY gives "frame" (an int
      from 0) or "time" (seconds from the start) and "joints": every joint as a list of [x, y, z]
      in the skeleton's order, or some of them by name, {"right_wrist": [x, y, z], ...}.
        {"keys": [{"frame": 30, "joints": [[0.0, 0.95, 1.2], ...22 rows]},
                  {"time": 2.5, "joints": {"right_wrist": [0.4, 1.6, 2.0], "pelvis": [0, 0.9, 2.1]}}]}
  --path FILE  CSV whose header row names its columns among t, x, z, heading (x and z required;
      t in seconds; heading in degrees, which needs t), one point a row:
        t,x,z
        0,0,0
        2,0,1.5
        4,1.5,3
      or JSON {"points": [{"t": 0, "x": 0, "z": 0, "heading": 0}, ...]} with the same fields, every
      point the same ones. Without t the pelvis covers the path over the whole motion at the prompt's
      own speed; with t it is at each point at that time, moving straight between them.
  --layer PROMPT:PARTS  those body parts follow PROMPT ("a person waves with the right hand:right_arm");
      PARTS comma-separated among root, spine, head, left_arm, right_arm, arms, left_leg, right_leg,
      legs, upper_body, lower_body. Repeatable; no two layers may share a joint.
  --keep FILE:PARTS  features .npy (K, 263) of an existing motion, as `generate` writes it: those
      parts stay as they are, the rest follows the prompt; the motion gets the file's frames.
  --timeline FILE  instead of the prompt: JSON [{"prompt": "a person walks forward", "seconds": 4},
      ...] or CSV rows `prompt,seconds` (a header row `prompt,seconds` is optional; the last
      comma of a row is the one before the seconds); up to 60 s in all.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from typing import Sequence

from .common import EXIT_OK, Runner, progress_bar


def _directing_help() -> str:
    """The module docstring's part on directing files: `generate --help` ends with it."""
    return "directing files" + __doc__.split("Directing files", 1)[1].rstrip()


def add_generate(subparsers) -> Runner:
    p = subparsers.add_parser("generate", help="generate motion from a text prompt with a trained checkpoint",
                              epilog=_directing_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("prompt", nargs="?", help="what the motion shows (omitted with --timeline)")
    p.add_argument("--model", required=True, help="checkpoint written by `flowmotion train`")
    p.add_argument("--out", required=True,
                   help="file to write: .npy (features), .bvh, .exr or results.npy; with -n > 1, NAME_i.EXT")
    p.add_argument("--seconds", type=float,
                   help="duration (default: the one the prompt's words imply, where the checkpoint has a length "
                        "estimator; 6 s otherwise; lengthened to reach the last keyframe, timed path point and "
                        "the start's frames)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--guidance", type=float, default=2.5)
    p.add_argument("--steps", type=int, help="solver steps (default: 100; ddim 50; ddpm takes exactly 1000)")
    p.add_argument("--solver", choices=("euler", "midpoint", "heun", "ddpm", "ddim"),
                   help="euler (default), midpoint, heun for flow checkpoints; ddim (default), ddpm for diffusion")
    p.add_argument("-n", type=int, default=1, help="motions to generate")
    p.add_argument("--precision", default="float32", choices=("float32", "bfloat16"),
                   help="the network's arithmetic (bfloat16: faster on AVX-512-BF16 CPUs)")
    p.add_argument("--no-compose", dest="compose", action="store_false",
                   help="generate a prompt of several actions as one sentence, not clause by clause")
    p.add_argument("--smoothing", type=float, default=None,
                   help="sigma in frames of the output's Gaussian over time (default: the sampler's; 0: none)")
    p.add_argument("--time-exponent", type=float,
                   help="flow solvers' time grid (i / steps)^P (default: the sampler's, 2; 1: uniform)")
    p.add_argument("--json", action="store_true", help="print what was written as JSON, no progress bar")
    d = p.add_argument_group("directing", "what the motion must do besides what its prompt says (files below).\n"
                             "A directed motion stands where its constraints put it: the .bvh, .exr and results.npy\n"
                             "written are placed in the world, .npy features start at the origin (the placement is\n"
                             "printed, and in --json).")
    d.add_argument("--start", metavar="FILE",
                   help="begin with these joints (.bvh, .exr, .npy (22, 3) or (K, 22, 3)), or continue the motion "
                        "of these features (.npy (K, 263))")
    d.add_argument("--start-frames", type=int, metavar="N",
                   help="how many of the start file's last frames to begin with (default: 4; a single pose: it)")
    d.add_argument("--keyframes", metavar="FILE", help="JSON of poses or joints at frames or times to pass through")
    d.add_argument("--path", metavar="FILE",
                   help="the pelvis's path on the ground: CSV (t,x,z,heading columns) or JSON")
    d.add_argument("--loop", action="store_true", help="the last frame flows into the first (the motion repeats)")
    d.add_argument("--loop-in-place", action="store_true", help="loop and bring the pelvis back to where it started")
    d.add_argument("--layer", action="append", metavar="PROMPT:PARTS",
                   help="those body parts follow their own prompt at the same time (repeatable), "
                        "e.g. 'a person waves with the right hand:right_arm'")
    d.add_argument("--keep", metavar="FILE:PARTS",
                   help="keep those parts of the motion in FILE (features .npy) and generate the rest")
    d.add_argument("--timeline", metavar="FILE",
                   help="a motion of consecutive prompts (JSON or CSV of prompt and seconds), in place of PROMPT")
    return _run_generate


def _input_error(path: str, message: str) -> ValueError:
    return ValueError(f"{path}: {message}")


def _read_text(path: str) -> str:
    try:
        with open(path, encoding="utf-8") as file:
            return file.read()
    except UnicodeDecodeError as error:
        raise _input_error(path, f"is not UTF-8 text ({error.reason} at byte {error.start})") from None
    except OSError as error:
        raise _input_error(path, f"cannot be read ({error.strerror or error})") from None


def _read_json(path: str):
    import json

    try:
        return json.loads(_read_text(path))
    except json.JSONDecodeError as error:
        message = f"is not valid JSON: {error.msg} at line {error.lineno} column {error.colno}"
        raise _input_error(path, message) from None


def _read_csv(path: str) -> list[tuple[int, list[str]]]:
    """(line number, cells as written) of every row that is not blank."""
    import csv
    import io as text_io

    rows = []
    reader = csv.reader(text_io.StringIO(_read_text(path), newline=""))
    try:
        for cells in reader:
            if any(cell.strip() for cell in cells):
                rows.append((reader.line_num, cells))
    except csv.Error as error:
        raise _input_error(path, f"is not valid CSV: {error} (line {reader.line_num})") from None
    return rows


def _json_number(value, where: str, low: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{where} must be a number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:  # an integer beyond any float
        number = math.inf
    if not math.isfinite(number):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    if low is not None and number < low:
        raise ValueError(f"{where} must be at least {low:g}, got {value!r}")
    return number


def _nearest_frame(frames: float, where: str) -> int:
    if not math.isfinite(frames):
        raise ValueError(f"{where} lies beyond any motion")
    return int(math.floor(frames + 0.5))


def _csv_number(text: str, where: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{where} must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {text!r}")
    return value


def _json_point(value, where: str) -> list[float]:
    if not isinstance(value, list) or len(value) != 3:
        raise ValueError(f"{where} must be [x, y, z], got {value!r}")
    return [_json_number(v, where) for v in value]


def _json_fields(item, allowed: Sequence[str], where: str) -> dict:
    if not isinstance(item, dict):
        raise ValueError(f"{where} must be an object, got {item!r}")
    unknown = [name for name in item if name not in allowed]
    if unknown:
        raise ValueError(f"{where}: unknown field {unknown[0]!r} (the fields are {', '.join(allowed)})")
    return item


def _finite_or_fail(array, path: str, names: Sequence[str] | None = None) -> None:
    """ValueError naming the frame (and joint or feature) of the first NaN or infinite value."""
    import numpy as np

    bad = np.argwhere(~np.isfinite(array))
    if len(bad):
        index = tuple(int(i) for i in bad[0])
        value = array[index]
        if array.ndim == 3:
            joint = names[index[1]] if names else str(index[1])
            raise _input_error(path, f"frame {index[0]}, joint {joint} holds {value} (positions must be finite)")
        raise _input_error(path, f"frame {index[0]}, feature {index[1]} holds {value} (features must be finite)")


def _resampled(joints, source_fps: float, target_fps: float):
    """joints [K, J, 3] at source_fps -> the same span at target_fps, linearly between frames."""
    import numpy as np

    if abs(source_fps - target_fps) <= 1e-3 * target_fps or joints.shape[0] == 1:
        return joints
    count = int(math.floor((joints.shape[0] - 1) * target_fps / source_fps + 1e-9)) + 1
    at = np.arange(count) * source_fps / target_fps  # in source frames
    low = np.minimum(np.floor(at).astype(int), joints.shape[0] - 1)
    high = np.minimum(low + 1, joints.shape[0] - 1)
    weight = (at - low)[:, None, None]
    return ((1 - weight) * joints[low] + weight * joints[high]).astype(np.float32)


def _read_motion_file(path: str, reader):
    """reader(path), a missing or unreadable file a ValueError (bad input) naming it."""
    try:
        return reader(path)
    except OSError as error:
        raise ValueError(str(error) if os.fspath(path) in str(error) else f"{path}: {error}") from None


def _read_features(path: str, generator, what: str):
    import numpy as np

    from .. import io, skeletons

    if not path.lower().endswith(".npy"):
        raise _input_error(path, f"{what} takes features as .npy")
    dim = skeletons.get(generator.skeleton).feature_dim
    array = _read_motion_file(path, io.read_npy)
    if array.ndim != 2 or array.shape[1] != dim or array.shape[0] < 1:
        raise _input_error(path, f"{what} takes features (frames, {dim}), got shape {tuple(array.shape)}")
    _finite_or_fail(array, path)
    return np.ascontiguousarray(array, dtype=np.float32)


def _motion_of_features(features, generator, path: str):
    from ..generate import Motion

    return Motion(features=features, fps=generator.fps, skeleton=generator.skeleton, prompt=os.path.basename(path),
                  seed=0)


def _read_start(path: str, frames: int | None, generator) -> tuple[object, int | None]:
    """--start FILE and --start-frames N -> generate()'s start and start_frames."""
    import numpy as np

    from .. import directing, io, skeletons

    names = generator.joint_names
    joint_count, dim = len(names), skeletons.get(generator.skeleton).feature_dim
    lower = path.lower()
    fps = generator.fps
    if lower.endswith(".bvh"):
        bvh = _read_motion_file(path, io.read_bvh)
        if bvh.joints is None or bvh.skeleton != generator.skeleton:
            missing = [name for name in names if name not in bvh.joint_names]
            raise _input_error(path, f"does not hold the {joint_count} joints of the '{generator.skeleton}' skeleton "
                                     f"by name (missing: {', '.join(missing[:5]) or 'none'}"
                                     f"{', ...' if len(missing) > 5 else ''}); write it with `flowmotion generate`")
        joints, fps = bvh.joints, bvh.fps
    elif lower.endswith(".exr"):
        exr = _read_motion_file(path, io.read_exr)
        if exr.skeleton != generator.skeleton or exr.joints.shape[1] != joint_count:
            raise _input_error(path, f"holds a '{exr.skeleton}' motion of {exr.joints.shape[1]} joints; the model's is "
                                     f"'{generator.skeleton}' with {joint_count}")
        joints, fps = exr.joints, exr.fps
    elif lower.endswith(".npy"):
        array = _read_motion_file(path, io.read_npy)
        if array.shape == (joint_count, 3):
            joints = array[None]
        elif array.ndim == 3 and array.shape[1:] == (joint_count, 3) and array.shape[0] >= 1:
            joints = array
        elif array.ndim == 2 and array.shape[1] == dim and array.shape[0] >= 1:
            _finite_or_fail(array, path)
            count = min(directing.DEFAULT_START_FRAMES, array.shape[0]) if frames is None else frames
            if not 1 <= count <= array.shape[0]:
                raise _input_error(path, f"--start-frames {frames}: the file has {array.shape[0]} frames")
            return _motion_of_features(np.ascontiguousarray(array, dtype=np.float32), generator, path), count
        else:
            raise _input_error(path, f"the start must be a pose ({joint_count}, 3), joints (frames, {joint_count}, 3) "
                                     f"or features (frames, {dim}), got shape {tuple(array.shape)}")
    else:
        raise _input_error(path, "the start must be a .bvh, .exr or .npy file")
    _finite_or_fail(joints, path, names)
    joints = _resampled(np.asarray(joints, dtype=np.float32), fps, generator.fps)
    if frames is None:
        count = 1 if joints.shape[0] == 1 else min(directing.DEFAULT_START_FRAMES, joints.shape[0])
    else:
        count = frames
    if not 1 <= count <= joints.shape[0]:
        resampled = abs(fps - generator.fps) > 1e-3 * generator.fps
        raise _input_error(path, f"--start-frames {frames}: the file has {joints.shape[0]} frames"
                                 + (f" at the model's {generator.fps:g} fps" if resampled else ""))
    return np.ascontiguousarray(joints[joints.shape[0] - count:]), None


def _read_keyframes(path: str, generator) -> dict:
    """--keyframes FILE -> generate()'s keyframes {frame: pose | {joint name: (x, y, z)}}."""
    names = generator.joint_names
    data = _read_json(path)
    file_fps = generator.fps
    if isinstance(data, dict):
        _json_fields(data, ("fps", "keys"), f"{path}")
        if "keys" not in data:
            raise _input_error(path, 'has no "keys" list')
        if "fps" in data:
            file_fps = _json_number(data["fps"], f"{path}: fps")
            if file_fps <= 0:
                raise _input_error(path, f"fps must be positive, got {data['fps']!r}")
        keys = data["keys"]
    else:
        keys = data
    if not isinstance(keys, list):
        raise _input_error(path, f"the keys must be a list, got {type(keys).__name__}")
    if not keys:
        raise _input_error(path, "holds no key")
    keyframes, source = {}, {}
    for i, key in enumerate(keys):
        where = f"{path}: key {i}"
        _json_fields(key, ("frame", "time", "joints"), where)
        if ("frame" in key) == ("time" in key):
            raise ValueError(f'{where} needs a "frame" or a "time" (one of them)')
        if "frame" in key:
            number = _json_number(key["frame"], f"{where}'s frame", 0)
            if number != int(number):
                raise ValueError(f"{where}'s frame must be a whole number, got {key['frame']!r}")
            frame = _nearest_frame(number * generator.fps / file_fps, f"{where}'s frame")
        else:
            frame = _nearest_frame(_json_number(key["time"], f"{where}'s time", 0) * generator.fps, f"{where}'s time")
        if "joints" not in key:
            raise ValueError(f'{where} has no "joints"')
        joints = key["joints"]
        if isinstance(joints, list):
            if len(joints) != len(names):
                raise ValueError(f"{where}: a whole pose lists all {len(names)} joints, got {len(joints)}")
            pose = [_json_point(p, f"{where}, joint {names[j]}") for j, p in enumerate(joints)]
        elif isinstance(joints, dict):
            if not joints:
                raise ValueError(f"{where} names no joint")
            pose = {}
            for name, p in joints.items():
                if name not in names:
                    raise ValueError(f"{where}: unknown joint {name!r}; the joints are {', '.join(names)}")
                pose[name] = _json_point(p, f"{where}, joint {name}")
        else:
            raise ValueError(f"{where}: joints must be a list of {len(names)} [x, y, z] or an object of joint names, "
                             f"got {joints!r}")
        if frame in keyframes:
            raise ValueError(f"{where} falls on frame {frame}, as key {source[frame]} does")
        keyframes[frame], source[frame] = pose, i
    return keyframes


PATH_COLUMNS = ("t", "x", "z", "heading")


def _path_rows(points: list[dict], path: str, where) -> list[list[float]]:
    """Points {column: value} -> generate()'s path rows: (x, z) or (t, x, z[, heading in radians])."""
    if len(points) < 2:
        raise _input_error(path, f"a path needs at least 2 points, got {len(points)}")
    columns = set(points[0])
    if "heading" in columns and "t" not in columns:
        raise _input_error(path, "a heading needs a time (t) at every point")
    rows = []
    for i, point in enumerate(points):
        if set(point) != columns:
            raise ValueError(f"{where(i)} gives {', '.join(sorted(point))}; the first point gives "
                             f"{', '.join(sorted(columns))} (every point gives the same)")
        row = [point[c] for c in ("t", "x", "z") if c in point]
        if "heading" in point:
            row.append(math.radians(point["heading"]))
        rows.append(row)
    return rows


def _read_path(path: str) -> list[list[float]]:
    """--path FILE (CSV or JSON) -> generate()'s path rows."""
    lower = path.lower()
    if lower.endswith(".json"):
        data = _read_json(path)
        if isinstance(data, dict):
            _json_fields(data, ("points",), path)
            if "points" not in data:
                raise _input_error(path, 'has no "points" list')
            data = data["points"]
        if not isinstance(data, list):
            raise _input_error(path, f"the points must be a list, got {type(data).__name__}")
        points = []
        for i, item in enumerate(data):
            where = f"{path}: point {i}"
            _json_fields(item, PATH_COLUMNS, where)
            for needed in ("x", "z"):
                if needed not in item:
                    raise ValueError(f'{where} has no "{needed}"')
            points.append({c: _json_number(v, f"{where}'s {c}") for c, v in item.items()})
        return _path_rows(points, path, lambda i: f"{path}: point {i}")
    if not lower.endswith(".csv"):
        raise _input_error(path, "a path is a .csv or .json file")
    rows = _read_csv(path)
    if not rows:
        raise _input_error(path, "is empty: it needs a header row naming its columns among t, x, z, heading")
    line, header = rows[0]
    header = [cell.strip().lower() for cell in header]
    for cell in header:
        if cell not in PATH_COLUMNS:
            raise _input_error(path, f"line {line}: unknown column {cell!r} (the header names columns among "
                                     "t, x, z, heading)")
        if header.count(cell) > 1:
            raise _input_error(path, f"line {line}: column {cell!r} appears twice")
    for needed in ("x", "z"):
        if needed not in header:
            raise _input_error(path, f"line {line}: the header has no {needed!r} column")
    points, lines = [], []
    for line, cells in rows[1:]:
        if len(cells) != len(header):
            raise _input_error(path, f"line {line}: {len(cells)} values for the {len(header)} columns "
                                     f"{','.join(header)}")
        points.append({c: _csv_number(v.strip(), f"{path}: line {line}, {c}") for c, v in zip(header, cells)})
        lines.append(line)
    return _path_rows(points, path, lambda i: f"{path}: line {lines[i]}")


def _read_timeline(path: str) -> list[tuple[str, float]]:
    """--timeline FILE (JSON or CSV) -> generate_timeline's [(prompt, seconds), ...]."""
    lower = path.lower()
    segments = []
    if lower.endswith(".json"):
        data = _read_json(path)
        if not isinstance(data, list):
            raise _input_error(path, 'a timeline is a list of {"prompt": ..., "seconds": ...}, '
                                     f"got {type(data).__name__}")
        for i, item in enumerate(data):
            where = f"{path}: segment {i}"
            _json_fields(item, ("prompt", "seconds"), where)
            if not isinstance(item.get("prompt"), str) or not item["prompt"].strip():
                raise ValueError(f"{where} needs a prompt (a non-empty string), got {item.get('prompt')!r}")
            if "seconds" not in item:
                raise ValueError(f'{where} has no "seconds"')
            seconds = _json_number(item["seconds"], f"{where}'s seconds")
            if seconds <= 0:
                raise ValueError(f"{where}'s seconds must be positive, got {item['seconds']!r}")
            segments.append((item["prompt"], seconds))
    elif lower.endswith(".csv"):
        rows = _read_csv(path)
        if rows and [cell.strip().lower() for cell in rows[0][1]] == ["prompt", "seconds"]:
            rows = rows[1:]
        for line, cells in rows:
            where = f"{path}: line {line}"
            if len(cells) < 2:
                raise ValueError(f"{where}: expected prompt,seconds, got {','.join(cells).strip()!r}")
            prompt = ",".join(cells[:-1]).strip()
            if not prompt:
                raise ValueError(f"{where}: the prompt is empty")
            seconds = _csv_number(cells[-1].strip(), f"{where}'s seconds")
            if seconds <= 0:
                raise ValueError(f"{where}'s seconds must be positive, got {cells[-1].strip()!r}")
            segments.append((prompt, seconds))
    else:
        raise _input_error(path, "a timeline is a .json or .csv file")
    if not segments:
        raise _input_error(path, "holds no segment")
    return segments


def _split_parts(value: str, flag: str, what: str) -> tuple[str, list[str]]:
    """'THING:part,part' -> (THING, [parts]), parts checked against the body parts."""
    from .. import directing

    head, colon, tail = value.rpartition(":")
    parts = [part.strip() for part in tail.split(",")]
    if not colon or not head.strip() or not any(parts):
        raise ValueError(f"{flag} {value!r}: expected {what}:PARTS, e.g. {what}:right_arm")
    for part in parts:
        if part not in directing.BODY_PARTS:
            raise ValueError(f"{flag} {value!r}: unknown body part {part!r}; the parts are "
                             f"{', '.join(directing.BODY_PARTS)}")
    return head.strip(), parts


def _out_checked(path: str) -> None:
    lower = path.lower()
    if not (os.path.basename(lower) == "results.npy" or lower.endswith((".npy", ".bvh", ".exr"))):
        raise ValueError(f"--out {path!r}: use .npy, .bvh, .exr or results.npy")


def _run_generate(args: argparse.Namespace) -> int:
    import json
    import warnings

    from ..generate import DEFAULT_SMOOTHING, Generator

    if args.timeline is not None and args.prompt is not None:
        raise ValueError("give a prompt or --timeline, not both")
    if args.timeline is None and args.prompt is None:
        raise ValueError("give a prompt (or --timeline FILE)")
    if args.timeline is not None and args.seconds is not None:
        raise ValueError("--seconds: a timeline's segments set its duration")
    if args.start_frames is not None and args.start is None:
        raise ValueError("--start-frames needs --start")
    _out_checked(args.out)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UserWarning)
        try:
            generator = Generator.load(args.model)
            # Every input read and checked before anything is generated or written.
            directed = {}
            if args.start is not None:
                directed["start"], directed["start_frames"] = _read_start(args.start, args.start_frames, generator)
            if args.keyframes is not None:
                directed["keyframes"] = _read_keyframes(args.keyframes, generator)
            if args.path is not None:
                directed["path"] = _read_path(args.path)
            if args.loop or args.loop_in_place:
                directed["loop"] = "in_place" if args.loop_in_place else True
            if args.layer:
                directed["layers"] = [_split_parts(layer, "--layer", "PROMPT") for layer in args.layer]
            if args.keep is not None:
                file, parts = _split_parts(args.keep, "--keep", "FILE")
                features = _read_features(file, generator, "--keep")
                directed["keep"] = (_motion_of_features(features, generator, file), parts)
            segments = _read_timeline(args.timeline) if args.timeline is not None else None
            progress = None if args.json else (lambda done, total: progress_bar("generate", done, total))
            options = dict(guidance=args.guidance, steps=args.steps, solver=args.solver, progress=progress,
                           precision=args.precision, compose=args.compose,
                           smoothing=DEFAULT_SMOOTHING if args.smoothing is None else args.smoothing,
                           time_exponent=args.time_exponent, **directed)
            if segments is not None:
                if args.n < 1:
                    raise ValueError(f"n must be at least 1, got {args.n}")
                motions = [generator.generate_timeline(segments, seed=args.seed + i, **options) for i in range(args.n)]
            else:
                motions = generator.generate(args.prompt, seconds=args.seconds, seed=args.seed, n=args.n, **options)
        finally:
            for warning in caught:
                print(f"flowmotion generate: warning: {warning.message}", file=sys.stderr)
    stem, extension = os.path.splitext(args.out)
    written = []
    for i, motion in enumerate(motions):
        path = args.out if len(motions) == 1 else f"{stem}_{i}{extension}"
        motion.save(path)
        item = {"path": path, "prompt": motion.prompt, "seed": motion.seed, "frames": int(motion.features.shape[0]),
                "fps": motion.fps, "clauses": list(motion.clauses)}
        if directed or segments is not None:
            p = motion.placement
            item["placement"] = {"x": p.x, "z": p.z, "yaw": p.yaw}
        written.append(item)
    if args.json:
        print(json.dumps(written))
    else:
        for item in written:
            clauses = item["clauses"]
            composed = f"; {len(clauses)} clauses: " + " | ".join(clauses) if len(clauses) > 1 else ""
            placed = ""
            if "placement" in item and any(item["placement"].values()):
                p = item["placement"]
                facing = (math.degrees(p["yaw"]) + 180.0) % 360.0 - 180.0
                placed = f"; placed at x {p['x']:.3f} m, z {p['z']:.3f} m, facing {facing:.1f} deg"
            print(f"wrote {item['path']} ({item['frames']} frames at {item['fps']} fps, seed {item['seed']}{composed}"
                  f"{placed})")
    return EXIT_OK
