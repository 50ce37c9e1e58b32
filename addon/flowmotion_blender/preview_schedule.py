"""When the live preview generates (pure Python, no bpy): edits that follow each other closely are one
edit, and a newer edit supersedes the preview under way instead of queueing behind it.

The interface hands this schedule a snapshot of everything a preview depends on (any value compared
with ==) on every poll; what the preview itself writes is not in the snapshot, so it never asks for
another preview. At most one preview job runs; a job is anything with cancel(), done and cancelled
(jobs.GenerationJob).
"""

from __future__ import annotations

# An edit starts a preview once nothing has changed for this long (seconds): a dragged field or curve
# point previews where it rests, not at every step of the drag.
DEBOUNCE_SECONDS = 0.3
# A preview's solver steps with the bundled preview model, reflowed for few steps: it passes as many
# label checks at 2 as at 10 (addon/README.md, Live preview, has the figures).
PREVIEW_STEPS = 2
# With a model file of the user's own, which previews with itself: at 5 steps the default model's motion
# lies as near Draft's as Draft's does to Standard's.
OWN_MODEL_PREVIEW_STEPS = 5
# How often the interface looks at the edits and at the preview job (seconds).
POLL_SECONDS = 0.1


class PreviewSchedule:
    """The edits seen, the preview job under way and what the shown preview was made from."""

    def __init__(self, debounce: float = DEBOUNCE_SECONDS):
        self.debounce = debounce
        self.latest = None       # the inputs last seen
        self.changed_at = None   # when they last changed (None: nothing seen yet)
        self.settled = None      # the inputs whose preview is shown (or whose failure was reported)
        self.job, self.job_inputs = None, None

    def observe(self, inputs, now: float) -> None:
        """Notes the inputs as they are at time now; a running job made from other inputs is cancelled."""
        if self.changed_at is None or inputs != self.latest:
            self.latest, self.changed_at = inputs, now
        if self.job is not None and not self.job.done and self.job_inputs != self.latest and not self.job.cancelled:
            self.job.cancel()

    def due(self, now: float) -> bool:
        """Whether a preview of the latest inputs should start now: none is running, those inputs are not
        the ones settled, and they have not changed for the debounce."""
        return (self.job is None and self.changed_at is not None and self.latest != self.settled
                and now - self.changed_at >= self.debounce)

    def started(self, job) -> None:
        """job generates the preview of the latest inputs."""
        self.job, self.job_inputs = job, self.latest

    def take_finished(self):
        """The job once it has finished -> (job, whether it is the latest inputs' preview), and the
        schedule free for the next one; (None, False) while it runs or when there is none. A
        cancelled job comes back as not current."""
        job = self.job
        if job is None or not job.done:
            return None, False
        current = not job.cancelled and self.job_inputs == self.latest
        if current:
            self.settled = self.job_inputs
        self.job, self.job_inputs = None, None
        return job, current

    def settle(self, inputs=None) -> None:
        """Takes inputs (default the latest) as shown: no preview of them will start (a failure
        reported once, or the scene a full generation has just made)."""
        self.settled = self.latest if inputs is None else inputs
