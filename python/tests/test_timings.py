"""The add-on's record of measured run times and its estimates (addon/flowmotion_blender/timings.py:
numpy only, no bpy). Run times here are made up from known costs, so the fit's answer is known."""

import pytest

from test_retarget import addon_module

timings = addon_module("timings")

FRAME_STEP, CLAUSE_STEP = 2e-4, 3e-3  # seconds a frame through one step, and what a clause adds to a step


def made_up_run(steps, motions, frames, clauses):
    seconds = steps * motions * (FRAME_STEP * frames + CLAUSE_STEP * clauses)
    return timings.Run(seconds=seconds, steps=steps, motions=motions, frames=frames, clauses=clauses)


def test_no_estimate_before_a_run_is_measured():
    assert timings.Timings().estimate(steps=50, motions=1, frames=80, clauses=1) is None


def test_the_estimate_is_fitted_to_the_runs_by_length_and_clauses():
    record = timings.Timings()
    for shape in ((10, 1, 80, 1), (50, 1, 120, 2), (50, 2, 40, 1), (100, 1, 196, 3)):
        record.add(made_up_run(*shape))
    for shape in ((50, 1, 80, 1), (10, 3, 160, 4)):
        assert record.estimate(steps=shape[0], motions=shape[1], frames=shape[2], clauses=shape[3]) == \
            pytest.approx(made_up_run(*shape).seconds, rel=1e-9)


def test_runs_of_one_shape_give_a_cost_per_frame_step():
    record = timings.Timings([timings.Run(seconds=2.0, steps=10, motions=1, frames=80, clauses=1)])
    assert record.estimate(steps=10, motions=1, frames=80, clauses=1) == pytest.approx(2.0)
    assert record.estimate(steps=50, motions=2, frames=40, clauses=1) == pytest.approx(10.0)
    # A slower machine's runs give longer estimates: the estimate is the measurement's, not a constant.
    record.add(timings.Run(seconds=6.0, steps=10, motions=1, frames=80, clauses=1))
    assert record.estimate(steps=10, motions=1, frames=80, clauses=1) == pytest.approx(4.0)


def test_the_record_keeps_the_latest_runs_and_survives_a_bad_file(tmp_path):
    record = timings.Timings()
    for seconds in range(1, timings.KEPT_RUNS + 6):
        record.add(timings.Run(seconds=float(seconds), steps=10, motions=1, frames=80, clauses=1))
    record.add(timings.Run(seconds=0.0, steps=10, motions=1, frames=80, clauses=1))  # not a measurement
    assert [run.seconds for run in record.runs] == [float(s) for s in range(6, timings.KEPT_RUNS + 6)]
    path = str(tmp_path / "cache" / "timings.json")
    record.save(path)
    assert timings.Timings.load(path).runs == record.runs
    with open(path, "w") as handle:
        handle.write("{not json")
    assert timings.Timings.load(path).runs == []
    assert timings.Timings.load(str(tmp_path / "missing.json")).runs == []
