"""Background generation: the generator runs on a thread while a modal timer reports progress.

Nothing in the scene changes until the job has finished: a cancelled or failed job leaves it as it was.
flowmotion.Generator.generate runs without the GIL on the worker thread; it calls progress(done, total)
after each solver step and stops when the cancel token (flowmotion.CancelToken) is cancelled from the
interface thread.
"""

from __future__ import annotations

import dataclasses
import re
import threading
import time
from typing import Callable, Optional
import warnings

# The motions of the last run per scene (the variations list applies them), and the directing plan
# they were generated with (directing.Plan; None for a plain generation).
LAST_MOTIONS = {}
LAST_PLANS = {}


@dataclasses.dataclass(frozen=True)
class GenerationRequest:
    prompt: str
    seconds: Optional[float]  # None: the duration the prompt's words imply (the model's estimate)
    seed: int
    variations: int
    guidance: float
    steps: int
    solver: str
    compose: bool = True  # prompts of several actions generated clause by clause
    smooth: bool = True   # the generator's default output smoothing; False: the network's output as is
    precision: str = "float32"  # the network's arithmetic (properties.network_precision)
    # Directing: generate()'s start, keyframes, path, loop, layers and keep (directing.Plan.options).
    options: dict = dataclasses.field(default_factory=dict)
    timeline: tuple = ()  # ((prompt, seconds), ...): one motion of these rows instead of the prompt
    # A second pass for each motion: motion -> the options to generate it again with (same seed).
    second_pass: Optional[Callable] = None

    @property
    def passes(self) -> int:
        """Generator calls the job makes (the progress bar spans them all)."""
        first = self.variations if self.timeline else 1
        return first + (self.variations if self.second_pass is not None else 0)


class GenerationJob:
    """One generation on a worker thread. After done: motions (a list, seeds seed, seed + 1, ...) and
    the generator's warnings, or error; cancelled when cancel() was called (its motions are then
    discarded). cancel_token: an object with cancel() that the generator watches
    (flowmotion.CancelToken); None for a job run in place. set_threads: called on the generating
    thread first (flowmotion.runtime.set_threads with the configured count). activity: what the status
    line calls the job ("preview" for the live preview, which Esc does not stop)."""

    def __init__(self, generator, request: GenerationRequest, cancel_token=None, set_threads: Callable = None,
                 activity: str = "generating"):
        self.generator, self.request, self._token = generator, request, cancel_token
        self.activity = activity
        self._set_threads = set_threads  # OpenMP's thread count belongs to the thread that generates
        self.motions, self.error, self.warnings = None, None, []
        self._steps = (0, max(request.steps, 1))  # (done, total), written by the worker thread
        self._pass = 0  # generator calls finished
        self._cancelled = threading.Event()
        self._thread = threading.Thread(target=self._run, name="FlowMotion generation", daemon=True)
        self.started = self.finished = 0.0

    def _run(self):
        r = self.request
        try:
            if self._set_threads is not None:
                self._set_threads()
            # The generator's warnings (a truncated prompt, unknown words) are kept for the report (the
            # catch is process-wide: a warning from the interface thread meanwhile would land here too).
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                common = dict(guidance=r.guidance, steps=r.steps, solver=r.solver, progress=self._progress,
                              cancel=self._token, compose=r.compose, precision=r.precision,
                              **({} if r.smooth else {"smoothing": 0.0}))
                if r.timeline:
                    motions = []
                    for i in range(r.variations):
                        motions.append(self.generator.generate_timeline(list(r.timeline), seed=r.seed + i,
                                                                        **common, **r.options))
                        self._pass += 1
                else:
                    motions = self.generator.generate([r.prompt], seconds=r.seconds, seed=r.seed, n=r.variations,
                                                      **common, **r.options)
                    self._pass += 1
                if r.second_pass is not None:
                    again = []
                    for motion in motions:
                        options = r.second_pass(motion)
                        if r.timeline:
                            again.append(self.generator.generate_timeline(list(r.timeline), seed=motion.seed,
                                                                          **common, **options))
                        else:
                            again += self.generator.generate([r.prompt], seconds=r.seconds, seed=motion.seed, n=1,
                                                             **common, **options)
                        self._pass += 1
                    motions = again
            # The generator's own warnings (flowmotion.PromptWarning is a UserWarning); a library's
            # DeprecationWarning meanwhile is nothing the user can act on.
            self.warnings = [str(w.message) for w in caught if issubclass(w.category, UserWarning)]
            self.motions = list(motions)
        except Exception as error:  # handed to the interface thread, which reports it
            self.error = error
        self.finished = time.perf_counter()

    def _progress(self, done: int, total: int) -> None:
        self._steps = (done, max(total, 1))

    def start(self) -> "GenerationJob":
        self.started = time.perf_counter()
        self._thread.start()
        return self

    def run(self) -> "GenerationJob":
        """Runs on the calling thread (headless use)."""
        self.started = time.perf_counter()
        self._run()
        return self

    @property
    def done(self) -> bool:
        return self.finished > 0.0

    @property
    def cancelled(self) -> bool:
        return self._cancelled.is_set()

    def progress(self) -> float:
        """0..1: the share of solver steps done (over every generator call the job makes)."""
        done, total = self._steps
        passes = self.request.passes
        return min((min(self._pass, passes - 1) + done / total) / passes, 1.0)

    def status_line(self) -> str:
        """The status bar's text while the job runs."""
        done, total = self._steps
        passes = self.request.passes
        of = f" (pass {min(self._pass + 1, passes)} of {passes})" if passes > 1 else ""
        escape = ", Esc to cancel" if self.activity == "generating" else ""
        return f"FlowMotion: {self.activity}, step {done} of {total}{of} ({100.0 * self.progress():.0f}%){escape}"

    def cancel(self) -> None:
        self._cancelled.set()
        if self._token is not None:
            self._token.cancel()

    def wait(self, timeout: float = None) -> None:
        self._thread.join(timeout)

    def result(self) -> list:
        """The motions; raises the generator's error, or RuntimeError when cancelled."""
        if self.cancelled:
            raise RuntimeError("generation cancelled")
        if self.error is not None:
            raise self.error
        return self.motions


class ModelLoad:
    """The model's first load on a worker thread (seconds, during which the interface stays live).
    After done: generator, or error. Cancelling only stops waiting: the load runs on and is kept."""

    def __init__(self, load: Callable):
        self._load = load
        self.generator, self.error = None, None
        self.started = self.finished = 0.0
        self._thread = threading.Thread(target=self._run, name="FlowMotion model load", daemon=True)

    def _run(self):
        try:
            self.generator = self._load()
        except Exception as error:  # handed to the interface thread, which reports it
            self.error = error
        self.finished = time.perf_counter()

    def start(self) -> "ModelLoad":
        self.started = time.perf_counter()
        self._thread.start()
        return self

    @property
    def done(self) -> bool:
        return self.finished > 0.0

    def wait(self, timeout: float = None) -> None:
        self._thread.join(timeout)

    def status_line(self) -> str:
        return (f"FlowMotion: loading the model ({time.perf_counter() - self.started:.0f} s; first generation "
                "only), Esc to cancel")

    def result(self):
        if self.error is not None:
            raise self.error
        return self.generator


# The generator's warnings (native/src/model/tokenizer.cpp, sampler.cpp), read for the panel's summary.
_IGNORED = re.compile(r"^'(?P<word>.+)' unknown: ")
_READ_AS = re.compile(r"^'(?P<word>.+)' read as '(?P<known>.+)' \([^)]*\)$")
_TRUNCATED = re.compile(r"^text of (?P<words>\d+) words truncated to the encoder's (?P<kept>\d+)\b")
_TOO_MANY = re.compile(r" names (?P<count>\d+) actions in a row, too many for (?P<seconds>[0-9.]+) s\b"
                       r".*: generated as one$")


def warning_lines(messages) -> list:
    """The generator's warnings about a prompt as a few short lines, for the panel and the report:
    'ignored: una, camina', 'read as: persona as person', 'cut to its first 16 words (of 20)',
    '3 actions too many for 2 s: generated as one'; any other warning as it is. Each word once."""
    ignored, read_as, lines = [], [], []
    for message in messages:
        message = " ".join(str(message).split())
        match = _IGNORED.match(message)
        if match:
            ignored.append(match["word"])
            continue
        match = _READ_AS.match(message)
        if match:
            read_as.append(f"{match['word']} as {match['known']}")
            continue
        match = _TRUNCATED.match(message)
        if match:
            lines.append(f"prompt cut to its first {match['kept']} words (of {match['words']})")
            continue
        match = _TOO_MANY.search(message)
        if match:
            lines.append(f"{match['count']} actions too many for {match['seconds']} s: generated as one")
            continue
        lines.append(message)
    summary = []
    if ignored:
        summary.append("ignored: " + ", ".join(dict.fromkeys(ignored)))
    if read_as:
        summary.append("read as: " + ", ".join(dict.fromkeys(read_as)))
    return summary + list(dict.fromkeys(lines))


def contacts_of(motion, skeleton):
    """A motion's foot contacts [F, C] from its features (skeleton.layout["contacts"]), one row per
    joints frame; None when it has no features."""
    features = getattr(motion, "features", None)
    if features is None:
        return None
    frames = motion.joints.shape[0]
    return features[:frames, skeleton.layout["contacts"]] if features.shape[0] >= frames else None
