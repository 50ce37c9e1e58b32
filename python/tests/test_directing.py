"""Directed generation (Generator.generate's start, keyframes, path, loop, layers, keep and
generate_timeline) on a tiny model: each constraint is met in the world, each bad value named."""

from __future__ import annotations

import math

import numpy as np
import pytest

import flowmotion
from flowmotion import directing
from flowmotion.generate import FALLBACK_SECONDS, MAX_TIMELINE_SECONDS
from test_model import TINY, write_dataset

MM = 1e-3  # metres: the tolerance every constraint is met within
PROMPT = "a person walks forward"


# Every test runs on a model that guides in two passes a step and on one distilled to guide in one:
# the constraints are applied to the guided prediction, however it is made.
@pytest.fixture(scope="module", params=["two passes", "one pass"])
def generator(tmp_path_factory, request):
    root = tmp_path_factory.mktemp("directing")
    data = write_dataset(root / "data")
    flowmotion.train(data, root / "tiny.pt", steps=3, batch_size=4, **TINY)
    if request.param == "two passes":
        return flowmotion.Generator.load(root / "tiny.pt")
    flowmotion.train(data, root / "one-pass.pt", steps=3, batch_size=4, guidance_teacher=root / "tiny.pt", threads=1)
    return flowmotion.Generator.load(root / "one-pass.pt")


def generate(generator, prompt=PROMPT, **kwargs):
    return generator.generate(prompt, **({"seconds": 2.0, "steps": 2} | kwargs))[0]


def turned(joints, yaw, x=0.0, z=0.0):
    """joints [..., 3] turned by `yaw` about +Y (0 faces +Z, pi/2 +X) and moved by (x, 0, z)."""
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.array(joints, dtype=np.float64)
    out[..., 0], out[..., 2] = c * joints[..., 0] + s * joints[..., 2] + x, -s * joints[..., 0] + c * joints[..., 2] + z
    return out.astype(np.float32)


def headings(motion):
    """[F] the root's facing in the world (radians): the placement's yaw less the features' turns."""
    turns = np.concatenate([[0.0], np.cumsum(motion.features[:-1, 0].astype(np.float64))])
    return motion.placement.yaw - 2.0 * turns


def body_frame(motion):
    """[F, J, 3] world joints seen from the root: pelvis x, z subtracted, its facing turned back to +Z
    (heights stay heights), so that a pose repeated while the motion travels and turns compares."""
    joints = motion.joints.astype(np.float64)
    relative = joints - joints[:, :1] * np.array([1.0, 0.0, 1.0])
    yaw = -headings(motion)[:, None]
    c, s = np.cos(yaw), np.sin(yaw)
    x, z = relative[..., 0], relative[..., 2]
    return np.stack([c * x + s * z, relative[..., 1], -s * x + c * z], axis=-1)


def assert_within_mm(actual, expected):
    np.testing.assert_allclose(actual, expected, rtol=0, atol=MM)


def a_pose(generator, yaw=0.9, x=1.5, z=-2.0):
    """A pose of the skeleton (a generated frame's), turned and moved away from the origin."""
    pose = generate(generator, "someone jumps high", seed=11).joints[7]
    pose = pose - pose[0] * np.array([1, 0, 1], np.float32)
    return turned(pose, yaw, x, z)


# -- keyframes -------------------------------------------------------------------------------------------------


def test_whole_body_keyframes_are_met_in_the_world(generator):
    first, later = a_pose(generator), a_pose(generator, yaw=-2.0, x=2.5, z=-1.0)
    free = generate(generator)
    assert np.abs(free.joints[30] - later).max() > 0.1  # far from it unconstrained
    motion = generate(generator, keyframes={0: first, 30: later})
    assert motion.features.shape == free.features.shape
    assert_within_mm(motion.joints[0], first)
    assert_within_mm(motion.joints[30], later)
    # A whole-body key at frame 0 places the motion: it starts where the pose stands, facing its way.
    assert (motion.placement.x, motion.placement.z) == pytest.approx((first[0, 0], first[0, 2]), abs=1e-5)


def test_single_joint_keyframes_by_name_and_index(generator):
    names = generator.joint_names
    wrist, head = names.index("right_wrist"), names.index("head")
    motion = generate(generator, keyframes={12: {"right_wrist": (0.4, 1.6, 0.9)},
                                            25: {head: (0.2, 1.75, 0.5), "pelvis": (0.1, 0.95, 0.6)}})
    assert_within_mm(motion.joints[12, wrist], [0.4, 1.6, 0.9])
    assert_within_mm(motion.joints[25, head], [0.2, 1.75, 0.5])
    assert_within_mm(motion.joints[25, 0], [0.1, 0.95, 0.6])
    # Unkeyed, the motion starts at the origin (single-joint keys do not place it).
    assert (motion.placement.x, motion.placement.z) == (0.0, 0.0)


def test_keyframes_lengthen_a_motion_without_seconds(generator):
    fallback = round(FALLBACK_SECONDS * generator.fps)
    motion = generator.generate(PROMPT, steps=1, keyframes={fallback + 20: {"head": (0.0, 1.7, 1.0)}})[0]
    assert motion.features.shape[0] == fallback + 21
    assert_within_mm(motion.joints[fallback + 20, generator.joint_names.index("head")], [0.0, 1.7, 1.0])


# -- start -----------------------------------------------------------------------------------------------------


def test_a_start_pose_is_the_first_frame_where_it_stands(generator):
    pose = a_pose(generator)
    motion = generate(generator, start=pose)
    assert_within_mm(motion.joints[0], pose)
    assert (motion.placement.x, motion.placement.z) == pytest.approx((pose[0, 0], pose[0, 2]), abs=1e-5)


def test_start_joints_are_the_first_frames_and_start_frames_takes_the_last(generator):
    source = generate(generator, "someone jumps high", seed=5)
    joints = turned(source.joints[:6], 0.4, 1.0, 1.0)
    motion = generate(generator, start=joints)
    assert_within_mm(motion.joints[:6], joints)
    last_two = generate(generator, start=joints, start_frames=2)
    assert_within_mm(last_two.joints[:2], joints[-2:])


def test_a_continuation_starts_with_the_motions_last_frames_where_they_stood(generator):
    # A placed motion (it starts from a pose away from the origin, turned), continued.
    walk = generate(generator, start=a_pose(generator))
    assert abs(walk.placement.yaw) > 0.1 and abs(walk.placement.x) > 0.1
    k = directing.DEFAULT_START_FRAMES
    after = generate(generator, "someone jumps high", start=walk)
    assert_within_mm(after.joints[:k], walk.joints[-k:])
    np.testing.assert_array_equal(after.features[:k], walk.features[-k:])
    ten = generate(generator, "someone jumps high", start=walk, start_frames=10)
    assert_within_mm(ten.joints[:10], walk.joints[-10:])
    assert not np.allclose(ten.joints[10:12], walk.joints[-2:], atol=MM)  # the new motion goes on from there
    # Without seconds a continuation lasts the prompt's duration after the start's last frame.
    unset = generator.generate("someone jumps high", steps=1, start=walk)[0]
    assert unset.features.shape[0] == round(FALLBACK_SECONDS * generator.fps) + k - 1


# -- path ------------------------------------------------------------------------------------------------------


def test_a_timed_path_puts_the_pelvis_on_it_at_its_times(generator):
    path = [(0.0, 1.0, 2.0), (1.0, 1.5, 2.5), (1.9, 1.0, 3.5)]  # seconds, x, z
    motion = generate(generator, path=path)
    pelvis = motion.joints[:, 0, :].astype(np.float64)
    frames = [round(t * generator.fps) for t, _, _ in path]
    for frame, (_, x, z) in zip(frames, path):
        assert_within_mm(pelvis[frame, [0, 2]], [x, z])
    # Straight between the points, at constant speed.
    span = np.arange(frames[-1] + 1)
    times = [t * generator.fps for t, _, _ in path]
    assert_within_mm(pelvis[span, 0], np.interp(span, times, [p[1] for p in path]))
    assert_within_mm(pelvis[span, 2], np.interp(span, times, [p[2] for p in path]))
    # The first point is where the motion starts (facing the way its prompt travels along the path).
    assert (motion.placement.x, motion.placement.z) == pytest.approx((1.0, 2.0))


def test_a_timed_path_may_end_at_the_motions_duration(generator):
    motion = generate(generator, path=[(0.0, 0.0, 0.0), (2.0, 0.0, 1.0)])  # 2 s: 40 frames, 0..39
    assert_within_mm(motion.joints[-1, 0, [0, 2]], [0.0, 1.0])


def test_path_headings_set_the_facing(generator):
    path = [(0.0, 0.0, 0.0, 0.3), (1.0, 0.5, 0.5, 1.2), (1.9, 1.0, 0.5, -0.5)]
    motion = generate(generator, path=path)
    facing = headings(motion)
    for t, x, z, heading in path:
        frame = round(t * generator.fps)
        assert math.remainder(facing[frame] - heading, 2 * math.pi) == pytest.approx(0.0, abs=1e-4)
        assert_within_mm(motion.joints[frame, 0, [0, 2]], [x, z])


def test_an_untimed_path_runs_from_its_first_point_to_its_last(generator):
    path = np.array([(1.0, 1.0), (2.0, 1.0), (2.0, 3.0)])
    motion = generate(generator, path=path)
    pelvis = motion.joints[:, 0, :][:, [0, 2]].astype(np.float64)
    assert_within_mm(pelvis[0], path[0])
    assert_within_mm(pelvis[-1], path[-1])

    def distance(p):
        return min(np.linalg.norm(p - (a + np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0, 1) * (b - a)))
                   for a, b in zip(path[:-1], path[1:]))

    assert max(distance(p) for p in pelvis) < MM  # and on the path all the way
    # Without seconds it takes the prompt's duration.
    assert generator.generate(PROMPT, steps=1, path=path)[0].seconds == FALLBACK_SECONDS


def test_a_path_faster_than_the_data_warns(generator):
    with pytest.warns(flowmotion.PromptWarning, match="faster than"):
        generate(generator, seconds=1.0, path=[(0.0, 0.0, 0.0), (0.9, 80.0, 0.0)])


# -- loop ------------------------------------------------------------------------------------------------------


def test_a_loop_ends_in_the_pose_it_starts_with(generator):
    free = body_frame(generate(generator))
    assert np.abs(free[-1] - free[0]).max() > 0.01  # unconstrained it does not
    looped = generate(generator, loop=True)
    pose = body_frame(looped)
    assert_within_mm(pose[-1], pose[0])


def test_a_loop_in_place_also_brings_the_pelvis_back(generator):
    travelling = generate(generator, loop=True).joints
    assert np.linalg.norm(travelling[-1, 0] - travelling[0, 0]) > 0.01
    motion = generate(generator, loop="in_place")
    pose = body_frame(motion)
    assert_within_mm(pose[-1], pose[0])
    assert_within_mm(motion.joints[-1, 0], motion.joints[0, 0])


# -- keep ------------------------------------------------------------------------------------------------------


def test_kept_parts_stay_as_they_were(generator):
    source = generate(generator, "someone jumps high", seed=3)
    names = generator.joint_names
    arm = [names.index(n) for n in ("right_collar", "right_shoulder", "right_elbow", "right_wrist")]
    rest = [j for j in range(len(names)) if j not in arm and j != 0]
    # The root is generated anew, so the arm is kept as seen from it.
    kept = generator.generate(PROMPT, steps=2, keep=(source, "right_arm"))[0]
    assert kept.features.shape == source.features.shape  # the kept motion's length
    assert_within_mm(body_frame(kept)[:, arm], body_frame(source)[:, arm])
    assert np.abs(body_frame(kept)[:, rest] - body_frame(source)[:, rest]).max() > 0.01
    # With the root kept, the legs stay where they were in the world.
    legs = generator.generate(PROMPT, steps=2, keep=(source, "lower_body"))[0]
    lower = [names.index(n) for n in names if "hip" in n or "knee" in n or "ankle" in n or "foot" in n] + [0]
    assert_within_mm(legs.joints[:, lower], source.joints[:, lower])
    assert np.abs(legs.joints[:, arm] - source.joints[:, arm]).max() > 0.01


# -- layers ----------------------------------------------------------------------------------------------------


def test_a_layer_gives_its_parts_its_prompt(generator):
    plain = generate(generator)
    # A layer of the motion's own prompt changes nothing; one of another prompt changes the motion.
    same = generate(generator, layers=[(PROMPT, "right_arm")])
    np.testing.assert_allclose(same.features, plain.features, atol=1e-4)
    other = generate(generator, layers=[("someone jumps high", "right_arm")])
    assert other.features.shape == plain.features.shape
    assert np.abs(other.features - plain.features).max() > 1e-3
    # A layer over every part is that prompt's motion.
    whole = generate(generator, layers=[("someone jumps high", ["upper_body", "lower_body"])])
    np.testing.assert_allclose(whole.features, generate(generator, "someone jumps high").features, atol=1e-4)


def test_two_actions_at_once_are_the_body_and_a_layer_on_the_arms(generator):
    # "while" (and "as he", "at the same time") joins actions at once: the walk for the body, the wave
    # layered on the arms, as a request that asks for that layer.
    written = generate(generator, "a person walks forward while waving")
    layered = generate(generator, "a person walks forward", layers=[("a person waving", "arms")])
    np.testing.assert_array_equal(written.features, layered.features)
    assert written.clauses == ("a person walks forward while waving",)
    # In a sequence the clause of two actions at once keeps them together, then the next follows.
    both = generate(generator, "a person walks forward while waving, then jumps high", seconds=4.0)
    plain = generate(generator, "a person walks forward, then jumps high", seconds=4.0)
    assert both.clauses == ("a person walks forward while waving", "a person jumps high")
    assert both.clause_frames == plain.clause_frames
    first = slice(0, plain.clause_frames[0][1] - 6)  # before the cross-fade
    assert np.abs(both.features[first] - plain.features[first]).max() > 1e-3


def test_layers_claiming_a_joint_twice_raise(generator):
    with pytest.raises(ValueError, match="right_collar.*claims already"):
        generate(generator, layers=[("a person waves", "right_arm"), ("someone jumps high", "arms")])


# -- timeline --------------------------------------------------------------------------------------------------


def test_a_timeline_lasts_its_segments(generator):
    motion = generator.generate_timeline([(PROMPT, 4.0), ("someone jumps high", 3.5)], steps=1)
    assert motion.features.shape[0] == 150
    assert motion.clauses == (PROMPT, "someone jumps high")
    assert motion.clause_frames == ((0, 80), (80, 150))


def test_a_30_second_timeline_works_and_takes_constraints(generator):
    segments = [(PROMPT, 10.0), ("someone jumps high", 10.0), ("a woman kicks", 10.0)]
    motion = generator.generate_timeline(segments, steps=1, keyframes={450: {"head": (3.0, 1.7, 4.0)}})
    assert motion.features.shape[0] == 600 and np.isfinite(motion.features).all()
    assert_within_mm(motion.joints[450, generator.joint_names.index("head")], [3.0, 1.7, 4.0])


def test_a_timeline_over_60_seconds_or_looping_raises(generator):
    with pytest.raises(ValueError, match="61 s, more than the 60 s"):
        generator.generate_timeline([(PROMPT, 9.0)] * 6 + [(PROMPT, 7.0)], steps=1)
    assert MAX_TIMELINE_SECONDS == 60
    for loop in (True, "in_place"):
        with pytest.raises(ValueError, match="a timeline cannot loop"):
            generator.generate_timeline([(PROMPT, 4.0)], steps=1, loop=loop)
    with pytest.raises(TypeError, match="segment 1"):
        generator.generate_timeline([(PROMPT, 4.0), "someone jumps"], steps=1)
    with pytest.raises(ValueError, match="no segment"):
        generator.generate_timeline([], steps=1)


# -- bad values ------------------------------------------------------------------------------------------------


def _bad_cases(generator):
    pose = a_pose(generator)
    nan_pose = pose.copy()
    nan_pose[3, 1] = np.nan
    other = generate(generator, "someone jumps high", seed=2)  # 40 frames
    short = generate(generator, seconds=1.0)
    return [
        (dict(keyframes={40: pose}), ValueError, r"frame 40\) lies outside the motion's 40 frames"),
        (dict(keyframes={-1: pose}), ValueError, r"frame -1\) lies outside"),
        (dict(keyframes={10: nan_pose}), ValueError, "frame 10 holds a NaN"),
        (dict(keyframes={10: {"head": (0.0, math.inf, 0.0)}}), ValueError, "frame 10 holds a NaN or infinite"),
        (dict(keyframes={10: pose[:21]}), ValueError, r"\(22, 3\), got \(21, 3\)"),
        (dict(keyframes={10: {"head": (0.0, 1.0)}}), ValueError, r"\(x, y, z\), got shape \(1, 2\)"),
        (dict(keyframes={10: {"nose": (0.0, 1.0, 0.0)}}), ValueError, "unknown joint 'nose'"),
        (dict(keyframes={10: {22: (0.0, 1.0, 0.0)}}), ValueError, "joint 22 is not a name or an index 0..21"),
        (dict(keyframes={10.5: pose}), TypeError, "must be ints, got 10.5"),
        (dict(keyframes={"10": pose, 3: pose}), TypeError, "must be ints, got '10'"),
        (dict(keyframes=[pose]), TypeError, "keyframes must map frames to poses, got list"),
        (dict(keyframes={0: {"head": (0.0, 1.5, 0.0)}}), ValueError, "frame 0 must give every joint"),
        (dict(path=[(0.0, 0.0, 0.0), (1.9, 0.0, 2.0)], keyframes={20: {"pelvis": (5.0, 0.9, 5.0)}}), ValueError,
         "keyframe at frame 20 puts the pelvis .* from the path"),
        (dict(start=pose, keyframes={0: pose}), ValueError, r"frame 0\) falls on the start's frames 0..0"),
        (dict(start=other.joints[:40]), ValueError, "the start's 40 frames must be at least 1 and fewer than"),
        (dict(start=np.zeros((5, 21, 3))), ValueError, r"got shape \(5, 21, 3\)"),
        (dict(start=nan_pose), ValueError, "start holds a NaN"),
        (dict(start=np.zeros((22, 3))), ValueError, "give no facing"),
        (dict(start=other, start_frames=0), ValueError, "start_frames must be 1..40.*got 0"),
        (dict(start=other, start_frames=41), ValueError, "start_frames must be 1..40.*got 41"),
        (dict(start=other.joints[:5], start_frames=0), ValueError, "start_frames must be 1..5.*got 0"),
        (dict(start=other.joints[:5], start_frames=6), ValueError, "start_frames must be 1..5.*got 6"),
        (dict(start_frames=3), ValueError, r"start_frames \(3\) needs a start"),
        (dict(seconds=None, start=pose, keep=(other, "legs")), ValueError, "keep .* takes no start"),
        (dict(keep=(short, "legs")), ValueError, "has 20 frames; the new one has 40"),
        (dict(seconds=None, keep=(other, "tail")), ValueError, "unknown body part 'tail'"),
        (dict(seconds=None, keep=(other, [])), ValueError, "keep names no body part"),
        (dict(seconds=None, keep=other), TypeError, r"keep must be \(Motion, parts\)"),
        (dict(seconds=None, keep=(other, "lower_body"), path=[(0.0, 0.0), (1.0, 1.0)]), ValueError,
         "kept parts include the root"),
        (dict(layers=[("a person waves", "tail")]), ValueError, "layer 0: unknown body part 'tail'"),
        (dict(layers=["a person waves"]), TypeError, r"layer 0 must be \(prompt, parts\)"),
        (dict(layers=[("  ", "right_arm")]), ValueError, "layer 0's prompt is empty"),
        (dict(path=[(0.0, 0.0)]), ValueError, "at least 2 points, got 1"),
        (dict(path=[(0.0, 0.0), (math.nan, 1.0)]), ValueError, "the path holds a NaN"),
        (dict(path=[(0, 0, 0, 0, 0), (1, 1, 1, 1, 1)]), ValueError, r"got shape \(2, 5\)"),
        (dict(path=[(0.0, 0.0, 0.0), (5.0, 1.0, 1.0)]), ValueError, "path point 1 at frame 100 lies outside"),
        (dict(path=[(1.0, 0.0, 0.0), (0.5, 1.0, 1.0)]), ValueError, "path times must increase: point 1 at frame 10"),
        (dict(loop="yes"), ValueError, "loop must be False, True or 'in_place', got 'yes'"),
        (dict(loop="in_place", path=[(0.0, 0.0), (1.0, 1.0)]), ValueError, "a loop in place .* takes no path"),
        (dict(loop="in_place", keyframes={39: {"pelvis": (0.0, 0.9, 0.0)}}), ValueError, "pelvis key at the last"),
    ]


def test_bad_directing_values_raise_naming_the_value(generator):
    for kwargs, error, message in _bad_cases(generator):
        arguments = {"seconds": 2.0, "steps": 1} | kwargs
        if arguments["seconds"] is None:
            del arguments["seconds"]
        with pytest.raises(error, match=message):
            generator.generate(PROMPT, **arguments)


def test_body_parts_are_the_cores():
    assert directing.BODY_PARTS == ("root", "spine", "head", "left_arm", "right_arm", "arms", "left_leg", "right_leg",
                                    "legs", "upper_body", "lower_body")
    assert directing.parts_list("arms", "x") == ["arms"]
    with pytest.raises(ValueError, match="x: unknown body part 'wings'"):
        directing.parts_list(["arms", "wings"], "x")
