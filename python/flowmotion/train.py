"""Training a FlowMotion generator: ``flowmotion.train(data_dir, out, ...)``."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Callable, Mapping, Optional, Sequence

from . import _checks
from ._native_loader import load_native

_native = load_native()

PRESETS = ("paper", "big", "cpu")
OBJECTIVES = ("target", "velocity", "diffusion")
GUIDANCE_RANGE = tuple(_native.model.distilled_guidance_range)  # the scales a guidance distillation trains on
PRECISIONS = ("float32", "bfloat16")

CancelToken = _native.model.CancelToken

# Keyword options passed through to the core as they are (see native/include/flowmotion/model/trainer.hpp).
_INT_OPTIONS = ("width", "layers", "heads", "feedforward", "text_width", "text_layers", "text_heads",
                "text_feedforward", "text_embedding", "text_max_tokens", "text_steps", "text_batch_size",
                "decay_steps", "checkpoint_every", "log_every", "seed", "threads", "reflow_teacher_steps")
_FLOAT_OPTIONS = ("sigma_min", "dropout", "learning_rate", "weight_decay", "clip_norm", "ema_decay",
                  "condition_dropout")


@dataclass(frozen=True)
class Distributed:
    """This process's place in a data-parallel run (native/include/flowmotion/model/distributed.hpp):
    rank `rank` of `world_size`, joined through the store rank 0 hosts at `master` ("ADDR:PORT");
    `interface` is the network interface Gloo binds to (GLOO_SOCKET_IFNAME; None: loopback for a
    loopback master, else this host's address); a dead, hung or unreachable rank ends every rank
    within `timeout` seconds plus the step in progress."""

    world_size: int = 1
    rank: int = 0
    master: str = "127.0.0.1:29500"
    interface: Optional[str] = None
    timeout: float = 60.0
    agent_store_prefix: str = ""  # under torchrun's agent store (see from_environment)

    @staticmethod
    def from_environment(environ: Mapping[str, str] = os.environ) -> Optional["Distributed"]:
        """torchrun's variables (WORLD_SIZE, RANK, MASTER_ADDR, MASTER_PORT; GLOO_SOCKET_IFNAME), or
        None where WORLD_SIZE is not set. LOCAL_RANK is not needed: every rank runs on the CPU. Under
        torchrun's static rendezvous its agent hosts the store (TORCHELASTIC_USE_AGENT_STORE), and the
        ranks use it under torch's prefix for the attempt, as torch.distributed does."""
        if "WORLD_SIZE" not in environ:
            return None
        missing = [name for name in ("RANK", "MASTER_ADDR", "MASTER_PORT") if name not in environ]
        if missing:
            raise ValueError(f"WORLD_SIZE is set but {', '.join(missing)} not: set all of WORLD_SIZE, RANK, "
                             "MASTER_ADDR and MASTER_PORT (as torchrun does)")
        agent_store = environ.get("TORCHELASTIC_USE_AGENT_STORE") == "True"
        return Distributed(world_size=int(environ["WORLD_SIZE"]), rank=int(environ["RANK"]),
                           master=f"{environ['MASTER_ADDR']}:{environ['MASTER_PORT']}",
                           interface=environ.get("GLOO_SOCKET_IFNAME"),
                           agent_store_prefix=(f"/worker/attempt_{environ.get('TORCHELASTIC_RESTART_COUNT', '0')}"
                                               if agent_store else ""))

    def options(self) -> dict:
        """The core's option names (TrainOptions.distributed) and values."""
        address, separator, port = self.master.rpartition(":")
        if not separator or not address or not port.isdigit():
            raise ValueError(f"master must be ADDR:PORT, got {self.master!r}")
        options = {"world_size": self.world_size, "rank": self.rank, "master_addr": address.strip("[]"),
                   "master_port": int(port), "timeout": float(self.timeout)}
        if self.interface:
            options["interface"] = self.interface
        if self.agent_store_prefix:
            options["agent_store_prefix"] = self.agent_store_prefix
        return options


def free_port(address: str = "127.0.0.1") -> int:
    """A TCP port nothing listens on at `address` now (for a local run's master)."""
    with socket.socket() as probe:
        probe.bind((address, 0))
        return probe.getsockname()[1]


def run_local_ranks(processes: int, arguments: Sequence[str], timeout: float = 60.0) -> int:
    """Runs `python -m flowmotion train ARGUMENTS` as ranks 0..processes-1 of one run on this
    machine, joined on a free loopback port; returns 0 when every rank succeeded, else the first
    failing rank's exit status (after naming it on stderr). Each rank ends by itself within the
    timeout when another fails, so this only waits."""
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise ValueError(f"processes must be a positive int, got {processes!r}")
    master = f"127.0.0.1:{free_port()}"
    ranks = [subprocess.Popen([sys.executable, "-m", "flowmotion", "train", *arguments, "--world-size",
                               str(processes), "--rank", str(rank), "--master", master, "--timeout", str(timeout)])
             for rank in range(processes)]
    failed = None
    while any(rank.poll() is None for rank in ranks):
        time.sleep(0.2)
        if failed is None:
            failed = next((r for r, rank in enumerate(ranks) if rank.returncode not in (None, 0)), None)
    failed = next((r for r, rank in enumerate(ranks) if rank.returncode != 0), None) if failed is None else failed
    if failed is None:
        return 0
    print(f"flowmotion train: rank {failed} of {processes} failed first (exit status {ranks[failed].returncode})",
          file=sys.stderr)
    return ranks[failed].returncode or 1


def train(
    data_dir: str | os.PathLike,
    out: str | os.PathLike,
    preset: str = "cpu",
    objective: str = "target",
    steps: int = 10000,
    batch_size: int = 64,
    precision: str = "float32",
    resume: str | os.PathLike | None = None,
    log: str | os.PathLike | None = None,
    text_encoder_from: str | os.PathLike | None = None,
    init_from: str | os.PathLike | None = None,
    guidance_teacher: str | os.PathLike | None = None,
    reflow_teacher: str | os.PathLike | None = None,
    word_tokens: bool = False,
    distributed: Optional[Distributed] = None,
    progress: Optional[Callable[[dict], None]] = None,
    cancel: Optional[CancelToken] = None,
    **options,
) -> dict:
    """Trains a generator on a dataset in HumanML3D's layout and writes the checkpoint `out`.

    Defaults follow the paper: AdamW, learning rate 1e-4, 10% condition dropout, target-predictive
    objective; "velocity" is its MFM baseline, "diffusion" the MDM-style DDPM baseline (cosine schedule,
    1000 steps, the network predicting the clean motion) on the same network. `precision="bfloat16"`
    runs the network's passes in bfloat16 on float32 master weights (faster on CPUs with AVX-512-BF16;
    docs/training.md). `progress` receives a dict (phase, step, steps, loss, samples_per_second,
    eta_seconds, communication_seconds: a data-parallel step's mean wait for the gradients summed over
    the ranks after its backward pass) after every step (from the training thread); `cancel.cancel()`
    from any thread stops after the current step, leaving a valid checkpoint. `text_encoder_from` reuses
    the frozen text encoder of another checkpoint instead of pre-training one (models to be compared
    should share it). `word_tokens=True` conditions the network on the text encoder's per-word features
    as well as its sentence embedding. `init_from` warm-starts from another checkpoint of the same
    objective and data: its text encoder, and every generator parameter of the same name and shape (the
    others, such as the word projection it lacks, start fresh); optimiser and step count start anew.
    `guidance_teacher` distils that checkpoint's classifier-free guidance into one pass: the new model
    is a copy of it (text encoder, network, objective, word tokens) that also takes the guidance scale,
    trained at scales drawn from GUIDANCE_RANGE towards the teacher's guided output; every sample keeps
    its caption (no condition dropout). A resumed distillation needs the same teacher.
    `reflow_teacher` (a checkpoint that guides in one pass) reflows it for sampling in a few steps: a
    copy of it trained on the straight line from each sample's noise to where the teacher's sampler
    takes it (`reflow_teacher_steps` Euler steps, default 10), so that 1-4 steps land near there too.
    Further keyword options: the names in _INT_OPTIONS and _FLOAT_OPTIONS (network and text-encoder
    sizes, optimiser, EMA, checkpoint interval, seed, threads). `distributed` makes this process one
    rank of a data-parallel run (Distributed; docs/training.md): `batch_size` is then the global batch,
    split over the ranks, and rank 0 writes `out` and the log.
    Returns a dict with step, cancelled, last_loss and checkpoint.
    """
    if preset not in PRESETS:
        raise ValueError(f"preset must be one of {', '.join(PRESETS)}; got {preset!r}")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {', '.join(OBJECTIVES)}; got {objective!r}")
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {', '.join(PRECISIONS)}; got {precision!r}")
    for name, value in (("steps", steps), ("batch_size", batch_size)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"{name} must be a positive int, got {value!r}")
    if not os.path.isdir(data_dir):
        raise FileNotFoundError(f"data directory not found: {data_dir}")
    given = {"data_dir": os.fspath(data_dir), "out": os.fspath(out), "preset": preset, "objective": objective,
             "steps": steps, "batch_size": batch_size, "precision": precision}
    if resume is not None:
        given["resume"] = os.fspath(resume)
    if log is not None:
        given["log"] = os.fspath(log)
    if text_encoder_from is not None:
        if not os.path.isfile(text_encoder_from):
            raise FileNotFoundError(f"text encoder checkpoint not found: {text_encoder_from}")
        given["text_encoder_from"] = os.fspath(text_encoder_from)
    if init_from is not None:
        if not os.path.isfile(init_from):
            raise FileNotFoundError(f"checkpoint to start from not found: {init_from}")
        given["init_from"] = os.fspath(init_from)
    if guidance_teacher is not None:
        if not os.path.isfile(guidance_teacher):
            raise FileNotFoundError(f"guidance teacher checkpoint not found: {guidance_teacher}")
        given["guidance_teacher"] = os.fspath(guidance_teacher)
    if reflow_teacher is not None:
        if not os.path.isfile(reflow_teacher):
            raise FileNotFoundError(f"reflow teacher checkpoint not found: {reflow_teacher}")
        given["reflow_teacher"] = os.fspath(reflow_teacher)
    if not isinstance(word_tokens, bool):
        raise TypeError(f"word_tokens must be a bool, got {type(word_tokens).__name__}")
    given["word_tokens"] = word_tokens
    if distributed is not None:
        given.update(distributed.options())
    given.update(_checks.typed_options(options, _INT_OPTIONS, _FLOAT_OPTIONS, "train"))
    return dict(_native.model.train(given, progress, cancel))


def fit_lengths(checkpoint: str | os.PathLike, data_dir: str | os.PathLike, out: str | os.PathLike | None = None,
                ridge: float = _native.model.default_length_ridge) -> dict:
    """Adds a length estimator to a generator checkpoint, so that it can give a prompt without a set
    duration the one its words imply and size the clauses of a composed prompt (Generator.estimate_seconds):
    a ridge regression (penalty `ridge` on the weights) of log frames on the checkpoint's frozen sentence
    embeddings, fitted to the captions of one action of `data_dir`'s train split (the dataset the model
    was trained on). Writes a generation-only copy with it to `out` (default: over `checkpoint`).
    Returns {'train': score, 'validation': score}, each {'captions', 'r_squared' (of log frames),
    'median_error_frames'}; validation's captions are 0 without a val split."""
    if not os.path.isfile(checkpoint):
        raise FileNotFoundError(f"checkpoint not found: {checkpoint}")
    if not os.path.isdir(data_dir):
        raise FileNotFoundError(f"dataset directory not found: {data_dir}")
    if isinstance(ridge, bool) or not isinstance(ridge, (int, float)) or not ridge >= 0:
        raise ValueError(f"ridge must be a number >= 0, got {ridge!r}")
    out = checkpoint if out is None else out
    return _native.model.fit_lengths(os.fspath(checkpoint), os.fspath(data_dir), os.fspath(out), float(ridge))


def export_checkpoint(source: str | os.PathLike, out: str | os.PathLike) -> None:
    """Writes a generation-only copy of checkpoint `source` to `out`: the weights to generate with and
    the whole configuration, without the optimiser state (about a third of the size)."""
    if not os.path.isfile(source):
        raise FileNotFoundError(f"checkpoint not found: {source}")
    _native.model.export_checkpoint(os.fspath(source), os.fspath(out))
