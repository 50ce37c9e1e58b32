"""`flowmotion generate`'s directing flags (--start, --start-frames, --keyframes, --path, --loop,
--loop-in-place, --layer, --keep, --timeline) on a tiny model: the files are read as documented, the
motion written meets them in the world, and each bad file is a one-line error naming it (exit 2,
nothing written)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import flowmotion
from flowmotion import cli, directing
from flowmotion.cli import generation
from test_model import TINY, write_dataset

MM = 1e-3
PROMPT = "a person walks forward"


@pytest.fixture(scope="module")
def model(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli_directing")
    data = write_dataset(root / "data")
    flowmotion.train(data, root / "tiny.pt", steps=3, batch_size=4, **TINY)
    return root / "tiny.pt"


def run(model, capsys, *args, prompt=PROMPT, seconds="2"):
    """(exit code, JSON written or None, stderr) of `flowmotion generate`."""
    argv = ["generate", *([prompt] if prompt else []), "--model", str(model), "--steps", "2", "--json", *args]
    if seconds:
        argv += ["--seconds", seconds]
    code = cli.main(argv)
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == cli.EXIT_OK else None), err


def world_joints(path):
    """[F, J, 3] of a results.npy: the motion in the world."""
    results = np.load(path, allow_pickle=True).item()
    return results["motion"][0].transpose(2, 0, 1)[: int(results["lengths"][0])]


def assert_within_mm(actual, expected):
    np.testing.assert_allclose(actual, expected, rtol=0, atol=MM)


def a_pose(model, yaw=0.7, x=1.0, z=2.0):
    pose = flowmotion.Generator.load(model).generate("someone jumps high", seconds=1.0, steps=2, seed=4)[0].joints[5]
    pose = pose - pose[0] * np.array([1, 0, 1], np.float32)
    c, s = math.cos(yaw), math.sin(yaw)
    turned = pose.copy()
    turned[:, 0], turned[:, 2] = c * pose[:, 0] + s * pose[:, 2] + x, -s * pose[:, 0] + c * pose[:, 2] + z
    return turned


def test_the_help_documents_the_directing_files():
    parser, _ = cli.build_parser()
    text = parser._subparsers._group_actions[0].choices["generate"].format_help()
    for flag in ("--start", "--start-frames", "--keyframes", "--path", "--loop", "--loop-in-place", "--layer", "--keep",
                 "--timeline"):
        assert flag in text
    assert '"keys"' in text and "t,x,z" in text and '"prompt"' in text and "heading in degrees" in text
    # The documented default is the API's.
    assert f"default: {directing.DEFAULT_START_FRAMES} of" in generation.__doc__
    assert ", ".join(directing.BODY_PARTS) in " ".join(generation.__doc__.split())


# -- start -----------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("extension", [".bvh", ".exr", ".npy"])
def test_start_from_a_pose_file(model, tmp_path, capsys, extension):
    pose = a_pose(model)
    start = tmp_path / f"pose{extension}"
    if extension == ".npy":
        np.save(start, pose)
    elif extension == ".bvh":
        flowmotion.io.write_bvh(start, pose[None])
    else:
        flowmotion.io.write_exr(start, pose[None])
    out = tmp_path / "results.npy"
    code, written, _ = run(model, capsys, "--start", str(start), "--out", str(out))
    assert code == cli.EXIT_OK
    assert_within_mm(world_joints(out)[0], pose)
    assert written[0]["placement"]["x"] == pytest.approx(pose[0, 0], abs=1e-5)


def test_start_from_joints_takes_their_last_frames(model, tmp_path, capsys):
    motion = flowmotion.Generator.load(model).generate("someone jumps high", seconds=1.0, steps=2, seed=4)[0]
    joints = motion.joints[:8] + np.array([1.0, 0.0, -1.0], np.float32)
    np.save(tmp_path / "joints.npy", joints)
    out = tmp_path / "results.npy"
    k = directing.DEFAULT_START_FRAMES
    assert run(model, capsys, "--start", str(tmp_path / "joints.npy"), "--out", str(out))[0] == cli.EXIT_OK
    assert_within_mm(world_joints(out)[:k], joints[-k:])
    assert run(model, capsys, "--start", str(tmp_path / "joints.npy"), "--start-frames", "6", "--out", str(out))[0] == 0
    assert_within_mm(world_joints(out)[:6], joints[-6:])
    # A BVH at another frame rate is resampled to the model's 20 fps: 8 frames at 40 fps span 4 at 20.
    flowmotion.io.write_bvh(tmp_path / "fast.bvh", joints, fps=40)
    assert run(model, capsys, "--start", str(tmp_path / "fast.bvh"), "--start-frames", "4", "--out", str(out))[0] == 0
    assert_within_mm(world_joints(out)[:4], joints[0:8:2])


def test_start_from_features_continues_the_motion(model, tmp_path, capsys):
    walk = tmp_path / "walk.npy"
    assert run(model, capsys, "--out", str(walk), "--seed", "5")[0] == cli.EXIT_OK
    features = np.load(walk)
    before = flowmotion.features.recover_joints(features)  # at the origin, as the file holds it
    out = tmp_path / "results.npy"
    code, written, _ = run(model, capsys, "--start", str(walk), "--out", str(out), prompt="someone jumps high")
    assert code == cli.EXIT_OK
    k = directing.DEFAULT_START_FRAMES
    assert_within_mm(world_joints(out)[:k], before[-k:])
    code, written, _ = run(model, capsys, "--start", str(walk), "--start-frames", "12", "--out", str(out))
    assert code == cli.EXIT_OK and written[0]["frames"] == 40
    assert_within_mm(world_joints(out)[:12], before[-12:])


# -- keyframes, path, loop ----------------------------------------------------------------------------------


def test_keyframes_at_frames_and_times(model, tmp_path, capsys):
    pose = a_pose(model)
    names = flowmotion.Generator.load(model).joint_names
    keys = {"fps": 10, "keys": [{"frame": 5, "joints": pose.tolist()},  # frame 5 at 10 fps: 10 at 20
                                {"time": 1.5, "joints": {"right_wrist": [0.4, 1.6, 0.9], "pelvis": [0.5, 0.9, 1.0]}}]}
    (tmp_path / "keys.json").write_text(json.dumps(keys))
    out = tmp_path / "results.npy"
    assert run(model, capsys, "--keyframes", str(tmp_path / "keys.json"), "--out", str(out))[0] == cli.EXIT_OK
    joints = world_joints(out)
    assert_within_mm(joints[10], pose)
    assert_within_mm(joints[30, names.index("right_wrist")], [0.4, 1.6, 0.9])
    assert_within_mm(joints[30, 0], [0.5, 0.9, 1.0])
    # The keys alone, as a list; without --seconds the motion reaches the last key.
    (tmp_path / "list.json").write_text(json.dumps([{"frame": 130, "joints": {"head": [0, 1.7, 2]}}]))
    code, written, _ = run(model, capsys, "--keyframes", str(tmp_path / "list.json"), "--out", str(out), seconds=None)
    assert code == cli.EXIT_OK and written[0]["frames"] == 131
    assert_within_mm(world_joints(out)[130, names.index("head")], [0, 1.7, 2])


def test_a_timed_csv_path_with_headings_in_degrees(model, tmp_path, capsys):
    (tmp_path / "path.csv").write_text("t, x, z, heading\n0, 1, 2, 90\n1, 1.5, 2.5, 45\n\n1.9, 1, 3.5, -30\n")
    out = tmp_path / "results.npy"
    code, written, _ = run(model, capsys, "--path", str(tmp_path / "path.csv"), "--out", str(out))
    assert code == cli.EXIT_OK
    assert written[0]["placement"]["yaw"] == pytest.approx(math.pi / 2)
    pelvis = world_joints(out)[:, 0]
    for frame, x, z in ((0, 1, 2), (20, 1.5, 2.5), (38, 1, 3.5)):
        assert_within_mm(pelvis[frame, [0, 2]], [x, z])
    assert_within_mm(pelvis[10, [0, 2]], [1.25, 2.25])  # straight between the points
    # The heading at the last point, from the features' turns.
    plain = tmp_path / "features.npy"
    assert run(model, capsys, "--path", str(tmp_path / "path.csv"), "--out", str(plain))[0] == cli.EXIT_OK
    turns = np.concatenate([[0.0], np.cumsum(np.load(plain)[:-1, 0].astype(np.float64))])
    facing = written[0]["placement"]["yaw"] - 2 * turns
    assert math.remainder(facing[38] - math.radians(-30), 2 * math.pi) == pytest.approx(0, abs=1e-4)


def test_an_untimed_json_path(model, tmp_path, capsys):
    (tmp_path / "path.json").write_text(json.dumps({"points": [{"x": 1, "z": 1}, {"x": 2, "z": 1}, {"x": 2, "z": 3}]}))
    out = tmp_path / "results.npy"
    assert run(model, capsys, "--path", str(tmp_path / "path.json"), "--out", str(out))[0] == cli.EXIT_OK
    pelvis = world_joints(out)[:, 0]
    assert_within_mm(pelvis[0, [0, 2]], [1, 1])
    assert_within_mm(pelvis[-1, [0, 2]], [2, 3])


def test_loop_and_loop_in_place(model, tmp_path, capsys):
    out = tmp_path / "loop.npy"
    for flag in ("--loop", "--loop-in-place"):
        assert run(model, capsys, flag, "--out", str(out))[0] == cli.EXIT_OK
        motion = flowmotion.Motion(np.load(out), 20.0, "humanml3d", PROMPT, 0)
        # The pelvis height and the pose seen from the root.
        np.testing.assert_allclose(motion.features[-1, 3:], motion.features[0, 3:], atol=1e-4)
        joints = motion.joints
        assert (np.linalg.norm(joints[-1, 0, [0, 2]] - joints[0, 0, [0, 2]]) < MM) == (flag == "--loop-in-place")


def test_layers_and_keep(model, tmp_path, capsys):
    source = tmp_path / "source.npy"
    assert run(model, capsys, "--out", str(source), "--seed", "1", prompt="someone jumps high")[0] == cli.EXIT_OK
    plain, layered = tmp_path / "plain.npy", tmp_path / "layered.npy"
    assert run(model, capsys, "--out", str(plain))[0] == cli.EXIT_OK
    code, _, _ = run(model, capsys, "--layer", "someone jumps high: upper_body , lower_body", "--out", str(layered))
    assert code == cli.EXIT_OK  # a layer over every part: that prompt's motion
    assert np.abs(np.load(layered) - np.load(plain)).max() > 1e-3
    jump = tmp_path / "jump.npy"
    assert run(model, capsys, "--out", str(jump), prompt="someone jumps high")[0] == cli.EXIT_OK
    np.testing.assert_allclose(np.load(layered), np.load(jump), atol=1e-4)
    # Keep: the legs and root of the source, in the world; the motion takes its length.
    out = tmp_path / "results.npy"
    code, written, _ = run(model, capsys, "--keep", f"{source}:lower_body", "--layer", "a woman kicks:right_arm",
                           "--out", str(out), seconds=None)
    assert code == cli.EXIT_OK and written[0]["frames"] == 40
    legs = [0, 1, 2, 4, 5, 7, 8, 10, 11]
    assert_within_mm(world_joints(out)[:, legs], flowmotion.features.recover_joints(np.load(source))[:, legs])


def test_timelines_from_json_and_csv(model, tmp_path, capsys):
    (tmp_path / "timeline.json").write_text(json.dumps([{"prompt": PROMPT, "seconds": 4},
                                                        {"prompt": "someone jumps high", "seconds": 3.5}]))
    (tmp_path / "timeline.csv").write_text('prompt,seconds\na person walks, then waves,4\n"someone jumps high",3.5\n')
    out = tmp_path / "timeline.npy"
    code, written, _ = run(model, capsys, "--timeline", str(tmp_path / "timeline.json"), "--out", str(out), "-n", "2",
                           prompt=None, seconds=None)
    assert code == cli.EXIT_OK
    assert [(w["frames"], w["seed"], w["clauses"]) for w in written] == [
        (150, 0, [PROMPT, "someone jumps high"]), (150, 1, [PROMPT, "someone jumps high"])]
    assert np.load(tmp_path / "timeline_1.npy").shape == (150, 263)
    code, written, _ = run(model, capsys, "--timeline", str(tmp_path / "timeline.csv"), "--out", str(out),
                           prompt=None, seconds=None)
    assert code == cli.EXIT_OK
    assert written[0]["prompt"] == "a person walks, then waves | someone jumps high" and written[0]["frames"] == 150
    segments = [{"prompt": PROMPT, "seconds": 10}] * 3
    (tmp_path / "long.json").write_text(json.dumps(segments))
    code, written, _ = run(model, capsys, "--timeline", str(tmp_path / "long.json"), "--out", str(out), prompt=None,
                           seconds=None)
    assert code == cli.EXIT_OK and written[0]["frames"] == 600


# -- bad input -------------------------------------------------------------------------------------------------

BVH_OF_ANOTHER_RIG = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  End Site
  {
    OFFSET 0 1 0
  }
}
MOTION
Frames: 1
Frame Time: 0.05
0 1 0 0 0 0
"""


def _write_inputs(root, model):
    pose = a_pose(model)
    np.save(root / "pose.npy", pose)
    np.save(root / "features.npy", np.zeros((40, 263), np.float32))
    np.save(root / "short.npy", np.zeros((20, 263), np.float32))
    np.save(root / "joints21.npy", np.zeros((5, 21, 3), np.float32))
    nan = np.zeros((3, 22, 3), np.float32)
    nan[1, 15, 1] = np.nan
    np.save(root / "nan.npy", nan)
    (root / "garbage.bvh").write_text("not a bvh\n")
    (root / "rig.bvh").write_text(BVH_OF_ANOTHER_RIG)
    (root / "pose.txt").write_text("0 0 0\n")
    files = {
        "bad.json": "{\"keys\": [",
        "unknown_joint.json": json.dumps({"keys": [{"frame": 5, "joints": {"nose": [0, 1, 0]}}]}),
        "nan_key.json": '{"keys": [{"frame": 5, "joints": {"head": [0, NaN, 0]}}]}',
        "joints21.json": json.dumps({"keys": [{"frame": 5, "joints": [[0, 1, 0]] * 21}]}),
        "frame_and_time.json": json.dumps({"keys": [{"frame": 5, "time": 1, "joints": {"head": [0, 1, 0]}}]}),
        "no_frame.json": json.dumps({"keys": [{"joints": {"head": [0, 1, 0]}}]}),
        "half_frame.json": json.dumps({"keys": [{"frame": 2.5, "joints": {"head": [0, 1, 0]}}]}),
        "two_coordinates.json": json.dumps({"keys": [{"frame": 5, "joints": {"head": [0, 1]}}]}),
        "huge_frame.json": json.dumps({"keys": [{"frame": 1e308, "joints": {"head": [0, 1, 0]}}]}),
        "huge_time.json": json.dumps({"keys": [{"time": 1e308, "joints": {"head": [0, 1, 0]}}]}),
        "huge_integer.json": json.dumps({"points": [{"x": 0, "z": 0}, {"x": 10 ** 400, "z": 1}]}),
        "same_frame.json": json.dumps([{"frame": 10, "joints": {"head": [0, 1, 0]}},
                                       {"time": 0.5, "joints": {"neck": [0, 1, 0]}}]),
        "outside.json": json.dumps({"keys": [{"frame": 40, "joints": {"head": [0, 1, 0]}}]}),
        "off_path.json": json.dumps({"keys": [{"frame": 20, "joints": {"pelvis": [5, 0.9, 5]}}]}),
        "last_pelvis.json": json.dumps({"keys": [{"frame": 39, "joints": {"pelvis": [0, 0.9, 0]}}]}),
        "path.csv": "t,x,z\n0,0,0\n1.9,0,2\n",
        "untimed.csv": "x,z\n0,0\n1,1\n",
        "speed.csv": "t,x,z\n0,0,0\n1.9,300,0\n",
        "unknown_column.csv": "t,x,y\n0,0,0\n1,1,1\n",
        "no_z.csv": "t,x\n0,0\n1,1\n",
        "not_number.csv": "x,z\n0,0\n1,north\n",
        "nan_path.csv": "x,z\n0,0\nnan,1\n",
        "one_point.csv": "x,z\n0,0\n",
        "ragged.csv": "x,z\n0,0\n1\n",
        "heading_untimed.csv": "x,z,heading\n0,0,0\n1,1,0\n",
        "mixed.json": json.dumps({"points": [{"t": 0, "x": 0, "z": 0}, {"x": 1, "z": 1}]}),
        "path.txt": "0 0\n1 1\n",
        "timeline_61.json": json.dumps([{"prompt": PROMPT, "seconds": 9}] * 6 + [{"prompt": PROMPT, "seconds": 7}]),
        "timeline.json": json.dumps([{"prompt": PROMPT, "seconds": 4}]),
        "timeline_no_seconds.csv": "a person walks forward\n",
        "timeline_zero.csv": "a person walks forward,0\n",
        "timeline_empty.json": json.dumps([{"prompt": " ", "seconds": 4}]),
    }
    for name, text in files.items():
        (root / name).write_text(text)


# Each case: the arguments ({d}: the folder of the inputs above; without a prompt when the case says
# NO_PROMPT, without --seconds 2 when it says NO_SECONDS or gives its own) and what the error says.
NO_PROMPT, NO_SECONDS = "(no prompt)", "(no seconds)"
BAD_INPUTS = [
    (["--start", "{d}/absent.npy"], "cannot open NPY file '{d}/absent.npy'"),
    (["--start", "{d}/joints21.npy"], "{d}/joints21.npy: the start must be a pose (22, 3), joints (frames, 22, 3) or "
                                      "features (frames, 263), got shape (5, 21, 3)"),
    (["--start", "{d}/nan.npy"], "{d}/nan.npy: frame 1, joint head holds nan"),
    (["--start", "{d}/garbage.bvh"], "{d}/garbage.bvh:1: expected 'HIERARCHY', found 'not'"),
    (["--start", "{d}/rig.bvh"], "{d}/rig.bvh: does not hold the 22 joints of the 'humanml3d' skeleton by name"),
    (["--start", "{d}/pose.txt"], "{d}/pose.txt: the start must be a .bvh, .exr or .npy file"),
    (["--start", "{d}/pose.npy", "--start-frames", "2"], "{d}/pose.npy: --start-frames 2: the file has 1 frames"),
    (["--start", "{d}/features.npy", "--start-frames", "0"], "{d}/features.npy: --start-frames 0: the file has 40"),
    (["--start-frames", "2"], "--start-frames needs --start"),
    (["--start", "{d}/features.npy", "--start-frames", "30", "--seconds", "1"],
     "the start's 30 frames must be at least 1 and fewer than the motion's 20 frames"),
    (["--keyframes", "{d}/absent.json"], "{d}/absent.json: cannot be read (No such file or directory)"),
    (["--keyframes", "{d}/bad.json"], "{d}/bad.json: is not valid JSON"),
    (["--keyframes", "{d}/unknown_joint.json"], "{d}/unknown_joint.json: key 0: unknown joint 'nose'"),
    (["--keyframes", "{d}/nan_key.json"], "{d}/nan_key.json: key 0, joint head must be a finite number, got nan"),
    (["--keyframes", "{d}/joints21.json"], "{d}/joints21.json: key 0: a whole pose lists all 22 joints, got 21"),
    (["--keyframes", "{d}/frame_and_time.json"], '{d}/frame_and_time.json: key 0 needs a "frame" or a "time"'),
    (["--keyframes", "{d}/no_frame.json"], '{d}/no_frame.json: key 0 needs a "frame" or a "time"'),
    (["--keyframes", "{d}/half_frame.json"], "{d}/half_frame.json: key 0's frame must be a whole number, got 2.5"),
    (["--keyframes", "{d}/two_coordinates.json"], "{d}/two_coordinates.json: key 0, joint head must be [x, y, z], "
                                                  "got [0, 1]"),
    (["--keyframes", "{d}/huge_frame.json"], "{d}/huge_frame.json: key 0's frame lies beyond any motion"),
    (["--keyframes", "{d}/huge_time.json"], "{d}/huge_time.json: key 0's time lies beyond any motion"),
    (["--path", "{d}/huge_integer.json"], "{d}/huge_integer.json: point 1's x must be a finite number"),
    (["--keyframes", "{d}/same_frame.json"], "{d}/same_frame.json: key 1 falls on frame 10, as key 0 does"),
    (["--keyframes", "{d}/outside.json"], "keyframe 0 (frame 40) lies outside the motion's 40 frames"),
    (["--keyframes", "{d}/off_path.json", "--path", "{d}/path.csv"], "the keyframe at frame 20 puts the pelvis"),
    (["--keyframes", "{d}/last_pelvis.json", "--loop-in-place"], "a loop in place brings the pelvis back"),
    (["--path", "{d}/absent.csv"], "{d}/absent.csv: cannot be read"),
    (["--path", "{d}/unknown_column.csv"], "{d}/unknown_column.csv: line 1: unknown column 'y'"),
    (["--path", "{d}/no_z.csv"], "{d}/no_z.csv: line 1: the header has no 'z' column"),
    (["--path", "{d}/not_number.csv"], "{d}/not_number.csv: line 3, z must be a number, got 'north'"),
    (["--path", "{d}/nan_path.csv"], "{d}/nan_path.csv: line 3, x must be a finite number, got 'nan'"),
    (["--path", "{d}/one_point.csv"], "{d}/one_point.csv: a path needs at least 2 points, got 1"),
    (["--path", "{d}/ragged.csv"], "{d}/ragged.csv: line 3: 1 values for the 2 columns x,z"),
    (["--path", "{d}/heading_untimed.csv"], "{d}/heading_untimed.csv: a heading needs a time (t)"),
    (["--path", "{d}/mixed.json"], "{d}/mixed.json: point 1 gives x, z; the first point gives t, x, z"),
    (["--path", "{d}/path.txt"], "{d}/path.txt: a path is a .csv or .json file"),
    (["--path", "{d}/untimed.csv", "--loop-in-place"], "a loop in place brings the pelvis back"),
    (["--layer", "a person waves"], "--layer 'a person waves': expected PROMPT:PARTS"),
    (["--layer", "a person waves:tail"], "--layer 'a person waves:tail': unknown body part 'tail'"),
    (["--layer", "a person waves:right_arm", "--layer", "someone claps:arms"], "claims joint right_collar"),
    (["--keep", "{d}/absent.npy:legs"], "cannot open NPY file '{d}/absent.npy'"),
    (["--keep", "{d}/joints21.npy:legs"],
     "{d}/joints21.npy: --keep takes features (frames, 263), got shape (5, 21, 3)"),
    (["--keep", "{d}/features.npy:wings"], "--keep '{d}/features.npy:wings': unknown body part 'wings'"),
    (["--keep", "{d}/short.npy:legs"], "the motion to keep parts of has 20 frames; the new one has 40"),
    (["--keep", "{d}/features.npy:legs", "--start", "{d}/pose.npy", NO_SECONDS],
     "keep fixes the motion's frames already"),
    (["--timeline", "{d}/timeline_61.json", NO_PROMPT, NO_SECONDS], "the timeline lasts 61 s, more than the 60 s"),
    (["--timeline", "{d}/timeline.json", "--loop", NO_PROMPT, NO_SECONDS], "a timeline cannot loop"),
    (["--timeline", "{d}/timeline.json", NO_SECONDS], "give a prompt or --timeline, not both"),
    (["--timeline", "{d}/timeline.json", NO_PROMPT], "--seconds: a timeline's segments set its duration"),
    (["--timeline", "{d}/timeline_no_seconds.csv", NO_PROMPT, NO_SECONDS],
     "{d}/timeline_no_seconds.csv: line 1: expected prompt,seconds"),
    (["--timeline", "{d}/timeline_zero.csv", NO_PROMPT, NO_SECONDS],
     "{d}/timeline_zero.csv: line 1's seconds must be positive, got '0'"),
    (["--timeline", "{d}/timeline_empty.json", NO_PROMPT, NO_SECONDS],
     "{d}/timeline_empty.json: segment 0 needs a prompt"),
    (["--timeline", "{d}/absent.json", NO_PROMPT, NO_SECONDS], "{d}/absent.json: cannot be read"),
    ([NO_PROMPT], "give a prompt (or --timeline FILE)"),
    (["--out", "{d}/written.fbx"], "--out '{d}/written.fbx': use .npy, .bvh, .exr or results.npy"),
]


@pytest.mark.parametrize("arguments, message", BAD_INPUTS,
                         ids=[" ".join(a).replace("{d}/", "") for a, _ in BAD_INPUTS])
def test_bad_input_is_one_line_naming_it_and_writes_nothing(model, tmp_path, capsys, arguments, message):
    _write_inputs(tmp_path, model)
    given = [a.format(d=tmp_path) for a in arguments if a not in (NO_PROMPT, NO_SECONDS)]
    argv = ["generate", *([] if NO_PROMPT in arguments else [PROMPT]), "--model", str(model), "--steps", "1", "--json",
            "--out", str(tmp_path / "written.bvh"), *given]
    if NO_SECONDS not in arguments and "--seconds" not in given:
        argv += ["--seconds", "2"]
    assert cli.main(argv) == cli.EXIT_BAD_INPUT
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith("flowmotion generate: error: ")
    assert message.format(d=tmp_path) in lines[0]
    assert not any(p.name.startswith("written") for p in tmp_path.iterdir())


def test_warnings_go_to_stderr(model, tmp_path, capsys):
    (tmp_path / "fast.csv").write_text("t,x,z\n0,0,0\n1.9,300,0\n")
    code, written, err = run(model, capsys, "--path", str(tmp_path / "fast.csv"), "--out", str(tmp_path / "f.npy"))
    assert code == cli.EXIT_OK and written[0]["frames"] == 40
    assert "flowmotion generate: warning: the path asks the pelvis for" in err and "Traceback" not in err
