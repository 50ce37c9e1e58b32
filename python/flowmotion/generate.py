"""Generating motion from text: ``flowmotion.Generator.load(path).generate(prompts, ...)``."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable, Optional, Sequence
import warnings

import numpy as np

from . import features as motion_features
from . import directing
from . import io as motion_io
from ._native_loader import load_native

_native = load_native()

FLOW_SOLVERS = ("euler", "midpoint", "heun")  # checkpoints of the target and velocity objectives
DIFFUSION_SOLVERS = ("ddpm", "ddim")  # checkpoints of the diffusion objective
SOLVERS = FLOW_SOLVERS + DIFFUSION_SOLVERS
# Steps when none are given: ddpm runs every step of the diffusion schedule and takes no other number.
DEFAULT_STEPS = {"euler": 100, "midpoint": 100, "heun": 100, "ddim": 50, "ddpm": _native.model.diffusion_steps}
PRECISIONS = ("float32", "bfloat16")
MIN_SECONDS, MAX_SECONDS = _native.model.min_seconds, _native.model.max_seconds  # one window of the network
MAX_TIMELINE_SECONDS = _native.model.max_timeline_seconds
# The duration of a motion asked for without one, from a checkpoint without a length estimator.
FALLBACK_SECONDS = _native.model.fallback_seconds
# Sigma in frames of the Gaussian over time applied to generated motion (native/include/flowmotion/model/sampler.hpp).
DEFAULT_SMOOTHING = _native.model.default_smoothing
DEFAULT_TIME_EXPONENT = _native.model.default_time_exponent  # flow solvers' time grid (i / steps)^p

Cancelled = _native.model.Cancelled


class PromptWarning(UserWarning):
    """A prompt was truncated or holds words the text encoder does not know."""


@dataclass
class Motion:
    """One generated motion: HumanML3D features in data units (not normalised), frame rate, origin."""

    features: np.ndarray  # (F, D) float32
    fps: float
    skeleton: str
    prompt: str
    seed: int
    # The prompt's clauses, each generated on its own window (Generator.generate's compose); the
    # prompt alone when it names one action or was generated whole.
    clauses: tuple = ()
    # Each clause's own frames, (begin, end) in order, tiling the motion (the cross-fades reach 0.3 s
    # either side of each cut).
    clause_frames: tuple = ()
    # Where the features' canonical coordinates (frame 0 at the origin, facing +Z) lie in the world:
    # x, z in metres and yaw in radians; a directed motion stands where its constraints put it.
    placement: _native.model.Placement = field(default_factory=_native.model.Placement)

    @property
    def seconds(self) -> float:
        return self.features.shape[0] / self.fps

    @property
    def joints(self) -> np.ndarray:
        """(F, J, 3) joint positions in world metres, recovered from the features and placed."""
        return _native.model.place_joints(motion_features.recover_joints(self.features, self.skeleton), self.placement)

    @property
    def rotations(self) -> np.ndarray:
        """(F, J, 4) local rotations (w, x, y, z), the format's rotation route (no twist); the root's
        includes the placement's yaw."""
        rotations = motion_features.recover_rotations(self.features, self.skeleton).local_rotations
        half = 0.5 * self.placement.yaw
        w, y = rotations[:, 0, 0].copy(), rotations[:, 0, 2].copy()
        x, z = rotations[:, 0, 1].copy(), rotations[:, 0, 3].copy()
        c, s = np.cos(half), np.sin(half)  # (c, 0, s, 0) * (w, x, y, z)
        rotations[:, 0] = np.stack([c * w - s * y, c * x + s * z, c * y + s * w, c * z - s * x], axis=1)
        return rotations

    def save(self, path: str | os.PathLike) -> None:
        """Writes the motion, the format chosen by the name: results.npy (MDM's layout), .npy (the
        features), .bvh (a rig reproducing the joints) or .exr (joints and rotations, prompt and seed
        in the header)."""
        path = os.fspath(path)
        lower = path.lower()
        if os.path.basename(lower) == "results.npy":
            motion_io.write_results_npy(path, [self.joints], [self.prompt], [self.features.shape[0]])
        elif lower.endswith(".npy"):
            motion_io.write_npy(path, self.features)
        elif lower.endswith(".bvh"):
            motion_io.write_bvh(path, self.joints, fps=self.fps, skeleton=self.skeleton)
        elif lower.endswith(".exr"):
            motion_io.write_exr(path, self.joints, self.rotations, fps=self.fps, skeleton=self.skeleton,
                                attributes={"prompt": self.prompt, "seed": str(self.seed)})
        else:
            raise ValueError(f"cannot save a motion as {path!r}: use .npy, .bvh, .exr or results.npy")


def _check_number(name: str, value, low: float | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TypeError(f"{name} must be a number, got {type(value).__name__}")
    if low is not None and not value >= low:
        raise ValueError(f"{name} must be at least {low}, got {value}")
    return float(value)


def _prompt_list(prompts: str | Sequence[str]) -> list[str]:
    """One prompt or several as a list; TypeError for a non-str, ValueError for none or an empty one."""
    if isinstance(prompts, str):
        prompts = [prompts]
    prompts = list(prompts)
    if not prompts:
        raise ValueError("no prompt given")
    for i, prompt in enumerate(prompts):
        if not isinstance(prompt, str):
            raise TypeError(f"prompt {i} must be a str, got {type(prompt).__name__}")
        if not prompt.strip():
            raise ValueError(f"prompt {i} is empty")
    return prompts


def split_simultaneous(clause: str) -> tuple[str, str, list[str]] | None:
    """A clause of two actions at once, as generate() reads it: (the whole body's action, the upper
    body's, the body parts the second is layered on), each with the clause's subject ("a person walks
    forward while waving" -> ("a person walks forward", "a person waving", ["arms"])); None for one
    action, two of a kind, or actions in a row. "while", "as he/she/they" and "... at the same time"
    (or "simultaneously") join actions at once; a bare "and" joins a sequence."""
    if not isinstance(clause, str):
        raise TypeError(f"clause must be a str, got {type(clause).__name__}")
    return _native.model.split_simultaneous(clause)


def split_into_clauses(prompt: str) -> list[str]:
    """The clauses generate() composes a prompt of several actions from, in order, each with the
    sentence's subject ("a person walks forward, then jumps twice" -> ["a person walks forward",
    "a person jumps twice"]); [prompt] for one action. TypeError for a non-str, ValueError if empty."""
    if not isinstance(prompt, str):
        raise TypeError(f"prompt must be a str, got {type(prompt).__name__}")
    if not prompt.strip():
        raise ValueError("the prompt is empty")
    return _native.model.split_into_clauses(prompt)


class Generator:
    """A trained model, loaded from its checkpoint (the file holds everything needed to generate)."""

    def __init__(self, sampler, path: str):
        self._sampler = sampler
        self.path = path

    @classmethod
    def load(cls, path: str | os.PathLike) -> "Generator":
        path = os.fspath(path)
        return cls(_native.model.Sampler.load(path), path)

    @property
    def fps(self) -> float:
        return self._sampler.fps

    @property
    def skeleton(self) -> str:
        return self._sampler.skeleton

    @property
    def objective(self) -> str:
        """How the model was trained: "target", "velocity" (flow matching) or "diffusion"."""
        return self._sampler.objective

    @property
    def joint_names(self) -> list[str]:
        return self._sampler.joint_names

    @property
    def parameters(self) -> int:
        """Trainable scalars of the generator network (the text encoder not counted)."""
        return self._sampler.parameters

    @property
    def guides_in_one_pass(self) -> bool:
        """Whether the network takes the guidance scale as an input (distilled with
        `flowmotion train --guidance-teacher`): one pass a solver step instead of two."""
        return self._sampler.guides_in_one_pass

    @property
    def has_length_estimator(self) -> bool:
        """Whether the checkpoint estimates durations from text (`flowmotion fit-lengths` adds it)."""
        return self._sampler.has_length_estimator

    def estimate_seconds(self, prompts: str | Sequence[str], compose: bool = True) -> np.ndarray:
        """float [N]: the duration each prompt's words imply, which generate() uses when given no
        seconds: a ridge regression of log length on the sentence embedding, fitted to the training
        data's captions of one action; with compose, the sum of the prompt's clauses' durations. Within
        MIN_SECONDS..MAX_SECONDS, in whole frames. Raises ValueError for a bad prompt and for a
        checkpoint without a length estimator."""
        prompts = _prompt_list(prompts)
        if not isinstance(compose, bool):
            raise TypeError(f"compose must be a bool, got {type(compose).__name__}")
        if not self.has_length_estimator:
            raise ValueError(f"{self.path} has no length estimator: add one with `flowmotion fit-lengths`")
        return np.asarray(self._sampler.estimated_frames(prompts, compose), dtype=np.float64) / self.fps

    def text_embeddings(self, prompts: str | Sequence[str]) -> np.ndarray:
        """The frozen text encoder's sentence embeddings of `prompts`: float32 [N, E], unit length, so
        that `a @ b.T` is their cosine similarity (how differently the model is told two prompts).
        Raises ValueError for an empty prompt or one without a word."""
        return self._sampler.text_embeddings(_prompt_list(prompts))

    def generate(
        self,
        prompts: str | Sequence[str],
        seconds: Optional[float] = None,
        seed: int = 0,
        guidance: float = 2.5,
        steps: Optional[int] = None,
        solver: Optional[str] = None,
        n: int = 1,
        progress: Optional[Callable[[int, int], None]] = None,
        cancel=None,
        precision: str = "float32",
        compose: bool = True,
        smoothing: float = DEFAULT_SMOOTHING,
        time_exponent: Optional[float] = None,
        *,
        start=None,
        start_frames: Optional[int] = None,
        keyframes=None,
        path=None,
        loop=False,
        layers=None,
        keep=None,
    ) -> list[Motion]:
        """n motions per prompt, prompt-major; motion i uses noise seed `seed + i`.

        seconds=None gives each prompt the duration its words imply (estimate_seconds), or
        FALLBACK_SECONDS where the checkpoint has no length estimator; a number gives every prompt that.

        Runs without the GIL, so another thread may call `cancel.cancel()` (a flowmotion.CancelToken);
        `progress(done, total)` is called after each solver step. `solver`: euler (the default),
        midpoint or heun for flow checkpoints, ddim (the default) or ddpm for diffusion checkpoints;
        `steps` defaults to DEFAULT_STEPS of the solver (ddpm takes exactly its 1000). Raises ValueError
        for an empty prompt, seconds outside 0.5..9.8, steps < 1, negative guidance, an unknown solver or
        one for the other kind of checkpoint; warns (PromptWarning) for truncated prompts and unknown words.
        precision="bfloat16" runs the network in bfloat16 (the solver stays float32): faster on CPUs with
        AVX-512-BF16.
        compose=True splits a prompt of several actions in a row ("walks forward, then jumps twice and
        waves") into its clauses and generates each on its share of the motion, cross-faded over
        0.6 s (Motion.clauses says how it was split), each clause's share in proportion to its estimated
        duration where the checkpoint has a length estimator, equal shares otherwise; compose=False
        generates the sentence at once.
        smoothing: sigma in frames of a Gaussian filter over time applied to the motion (the foot
        contacts excepted); 0 gives the network's output as it is. Raises ValueError if negative.
        time_exponent: the flow solvers' time grid t_i = (i / steps)^time_exponent; None gives
        DEFAULT_TIME_EXPONENT (shorter steps near the noise, which keep hops and turns at few steps),
        1 the uniform grid. Raises ValueError unless a finite number > 0, or when given for a
        diffusion checkpoint (its solvers step through the diffusion schedule).

        Directing (world coordinates: metres, Y up, frames at `fps`; docs/directing.md):
        start: a Motion to continue (its last `start_frames` frames, DEFAULT_START_FRAMES unless
        given, become the new motion's first frames, where they stood), a pose [J, 3] or joints
        [K, J, 3] the motion starts with, where they stand and facing the way they face.
        keyframes: {frame: pose [J, 3] | {joint name or index: (x, y, z)}}; the motion passes
        through them (the pelvis's position is a place in the world, not only a pose).
        path: the pelvis's path on the ground, rows (x, z) covered over the motion at the prompt's
        own speed, or (t, x, z[, heading]) with t in seconds and heading a yaw in radians (0 faces
        +Z, pi/2 +X); the first point is where the motion starts unless a start or a keyframe at
        frame 0 says otherwise.
        loop: True makes the last frame flow into the first (the motion repeats every F - 1
        frames, travelling as it goes); "in_place" also brings the pelvis back.
        layers: [(prompt, parts)]: those body parts (directing.BODY_PARTS) follow their own prompt
        at the same time, the rest this one ("walks forward" with ("waves with the right hand",
        "right_arm")).
        keep: (motion, parts): those parts of an existing motion stay exactly as they are, the rest is
        generated from the prompt; the new motion has its length.
        Without seconds the motion lasts what the prompt implies, lengthened to reach the last
        keyframe or timed path point, and by a start's frames. Bad constraints raise ValueError
        naming the value; a path faster than the training data's motion warns (PromptWarning).
        """
        segments_given = isinstance(prompts, list) and prompts and isinstance(prompts[0], _native.model.TimelineSegment)
        timeline = prompts if segments_given else None
        prompts = [] if timeline else _prompt_list(prompts)
        if seconds is not None:
            seconds = _check_number("seconds", seconds)
            if not MIN_SECONDS <= seconds <= MAX_SECONDS:
                raise ValueError(f"seconds must be between {MIN_SECONDS} and {MAX_SECONDS}, got {seconds}")
        guidance = _check_number("guidance", guidance, 0.0)
        if solver is None:
            solver = "ddim" if self.objective == "diffusion" else "euler"
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {', '.join(SOLVERS)}; got {solver!r}")
        if steps is None:
            steps = DEFAULT_STEPS[solver]
        for name, value, low in (("steps", steps, 1), ("n", n, 1), ("seed", seed, 0)):
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"{name} must be an int, got {type(value).__name__}")
            if value < low:
                raise ValueError(f"{name} must be at least {low}, got {value}")
        if precision not in PRECISIONS:
            raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}; got {precision!r}")
        if not isinstance(compose, bool):
            raise TypeError(f"compose must be a bool, got {type(compose).__name__}")
        smoothing = _check_number("smoothing", smoothing, 0.0)
        if time_exponent is not None:  # the sampler checks its range
            time_exponent = _check_number("time_exponent", time_exponent)
        request = _native.model.GenerationRequest()
        if timeline:
            request.timeline = timeline
        else:
            request.prompts = prompts
        request.seconds = seconds
        request.seed = seed
        request.guidance = guidance
        request.steps = steps
        request.solver = solver
        request.per_prompt = n
        request.precision = precision
        request.compose = compose
        request.smoothing = smoothing
        request.time_exponent = time_exponent
        request.constraints = directing.build_constraints(self, start=start, start_frames=start_frames,
                                                          keyframes=keyframes, path=path, loop=loop, keep=keep)
        if layers is not None:
            request.layers = directing.layer_list(layers)
        return self._run(request, progress, cancel)

    def generate_timeline(self, segments: Sequence[tuple], seed: int = 0, **options) -> Motion:
        """One motion of consecutive (prompt, seconds) segments, up to MAX_TIMELINE_SECONDS in all,
        generated at once on windows of at most MAX_SECONDS that agree where they overlap, so the
        segments join without a seam. `options`: generate()'s guidance, steps, solver, progress, cancel,
        precision, compose, smoothing, time_exponent and start, keyframes, path, layers, keep
        (frames count from the timeline's start). A loop is refused: it would need the end to meet
        the start."""
        timeline = []
        for i, segment in enumerate(segments):
            if not (isinstance(segment, (tuple, list)) and len(segment) == 2 and isinstance(segment[0], str)):
                raise TypeError(f"timeline segment {i} must be (prompt, seconds), got {segment!r}")
            seconds = _check_number(f"segment {i}'s seconds", segment[1])
            timeline.append(_native.model.TimelineSegment(segment[0], seconds))
        if not timeline:
            raise ValueError("the timeline has no segment")
        if options.get("loop"):
            raise ValueError("a timeline cannot loop: loop one prompt, or chain the timeline's end into its start")
        for name in ("seconds", "n"):
            if name in options:
                raise TypeError(f"generate_timeline takes no {name!r}: the segments set the duration, one motion")
        return self.generate(timeline, seed=seed, **options)[0]

    def _run(self, request, progress, cancel) -> list[Motion]:
        result = self._sampler.generate(request, progress, cancel)
        for message in result["warnings"]:
            warnings.warn(message, PromptWarning, stacklevel=3)
        return [
            Motion(features=features, fps=self.fps, skeleton=self.skeleton, prompt=prompt, seed=int(s),
                   clauses=tuple(clauses), clause_frames=tuple(map(tuple, parts)), placement=placement)
            for features, prompt, s, clauses, parts, placement in zip(
                result["features"], result["prompts"], result["seeds"], result["clauses"], result["parts"],
                result["placements"])
        ]
