"""When the add-on's live preview generates (addon/flowmotion_blender/preview_schedule.py: pure Python,
no bpy): edits rest for the debounce first, a newer edit cancels the preview under way, and what is
shown or settled is not previewed again."""

from test_retarget import addon_module

preview_schedule = addon_module("preview_schedule")
DEBOUNCE = 0.5


class FakeJob:
    def __init__(self):
        self.done = self.cancelled = False

    def cancel(self):
        self.cancelled = True


def started(schedule):
    job = FakeJob()
    schedule.started(job)
    return job


def test_an_edit_is_due_once_it_has_rested_for_the_debounce():
    schedule = preview_schedule.PreviewSchedule(debounce=DEBOUNCE)
    assert not schedule.due(10.0)  # nothing seen yet
    schedule.observe("walks", 0.0)
    schedule.observe("walks", 0.3)
    assert not schedule.due(0.3)
    schedule.observe("jumps", 0.4)  # a further edit starts the wait again
    assert not schedule.due(0.8) and schedule.due(0.9)


def test_a_newer_edit_cancels_the_running_preview_and_only_the_newest_is_shown():
    schedule = preview_schedule.PreviewSchedule(debounce=DEBOUNCE)
    schedule.observe("walks", 0.0)
    first = started(schedule)
    assert not schedule.due(5.0)  # one preview at a time
    schedule.observe("walks", 0.1)
    assert not first.cancelled  # the same inputs: it runs on
    schedule.observe("jumps", 0.2)
    assert first.cancelled
    assert schedule.take_finished() == (None, False)  # still stopping
    first.done = True
    assert schedule.take_finished() == (first, False)  # cancelled: not shown
    assert schedule.due(0.8)
    second = started(schedule)
    second.done = True
    assert schedule.take_finished() == (second, True) and schedule.settled == "jumps"
    assert not schedule.due(100.0)  # shown: nothing more to do until the next edit


def test_settled_inputs_are_not_previewed():
    schedule = preview_schedule.PreviewSchedule(debounce=DEBOUNCE)
    schedule.observe("", 0.0)
    schedule.settle()  # e.g. an empty prompt's error, said once
    assert not schedule.due(5.0)
    schedule.settle("jumps")  # e.g. what a full generation has just made
    schedule.observe("jumps", 6.0)
    assert not schedule.due(10.0)
    schedule.observe("waves", 11.0)
    assert schedule.due(11.0 + DEBOUNCE)
