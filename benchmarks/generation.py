"""Generation and training speed of the `paper` and `cpu` presets, C++ core against PyTorch eager.

Prints a table: seconds to generate one 6-second motion (120 frames, 100 Euler steps, guidance 2.5,
so 100 network evaluations of a batch of 2) in float32 and with the network in bfloat16, the achieved
GFLOP/s of its matrix work, training samples per second at batch 64 (steps after the first; under
tcmalloc when installed, as `flowmotion train` runs), and the
peak memory of each. The PyTorch-eager column runs the same weights (torch.load of the checkpoint)
through torch.nn in a Python loop. Each measurement runs in a child process of its own, so its peak
resident set (from wait4) is that phase's alone. The weights are untrained: speed does not depend on
them.

    PYTHONPATH=python /usr/bin/python3 benchmarks/generation.py [--presets paper cpu] [--threads 2]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import flowmotion
from flowmotion import allocator

FRAMES = 120
STEPS = 100
GUIDANCE = 2.5
TRAIN_BATCH = 64
TRAIN_STEPS = 4
PROMPT = "a person walks forward"
PRESETS = {"paper": (512, 8, 1024), "big": (512, 8, 2048), "cpu": (256, 4, 1024)}  # width, layers, ff


def write_dataset(root: Path, clips: int = 64) -> Path:
    (root / "new_joint_vecs").mkdir(parents=True)
    (root / "texts").mkdir()
    np.save(root / "Mean.npy", np.zeros(263, np.float32))
    np.save(root / "Std.npy", np.ones(263, np.float32))
    rng = np.random.default_rng(0)
    for clip in range(clips):
        np.save(root / "new_joint_vecs" / f"{clip:06d}.npy", rng.standard_normal((196, 263)).astype(np.float32))
        (root / "texts" / f"{clip:06d}.txt").write_text(f"{PROMPT} number {clip}#a/DET#0.0#0.0\n")
    (root / "train.txt").write_text("".join(f"{clip:06d}\n" for clip in range(clips)))
    return root


def matrix_flops(width: int, layers: int, feedforward: int, features: int = 263, text: int = 512) -> float:
    """Multiply-adds x 2 of one network evaluation on a batch of 2 x (FRAMES + 1) tokens."""
    tokens = 2 * (FRAMES + 1)
    per_token = 2 * (features * width + width * features)  # input and output projections
    per_token += layers * 2 * (4 * width * width + 2 * width * feedforward)  # attention projections, MLP
    attention = layers * 2 * 2 * 2 * (FRAMES + 1) ** 2 * width  # QK^T and AV for 2 sequences
    condition = 2 * 2 * (text * width + 2 * width * width)
    return tokens * per_token + attention + condition


def eager_generate(checkpoint: Path, threads: int) -> float:
    """Seconds for the same sampling loop in PyTorch eager, loading the checkpoint's weights."""
    import torch
    from torch import nn

    torch.set_num_threads(threads)
    stored = torch.load(str(checkpoint))
    config = stored["config"]["network"]
    d = config["width"]

    class Network(nn.Module):
        def __init__(self):
            super().__init__()
            self.input_projection = nn.Linear(config["motion_features"], d)
            self.text_projection = nn.Linear(config["text_features"], d)
            self.time_mlp = nn.Sequential(nn.Linear(d, d), nn.SiLU(), nn.Linear(d, d))
            layer = nn.TransformerEncoderLayer(d, config["heads"], config["feedforward"], config["dropout"],
                                               activation="gelu")
            self.encoder = nn.TransformerEncoder(layer, config["layers"], enable_nested_tensor=False)
            self.output_projection = nn.Linear(d, config["motion_features"])
            frequencies = torch.exp(torch.arange(0, d, 2) * (-math.log(10000.0) / d))
            self.frequencies = frequencies

        def sinusoids(self, positions):
            angles = positions[:, None] * self.frequencies
            return torch.stack([torch.sin(angles), torch.cos(angles)], 2).reshape(positions.shape[0], d)

        def forward(self, x, t, text):
            condition = self.text_projection(text) + self.time_mlp(self.sinusoids(t * 1000.0))
            tokens = torch.cat([condition[:, None], self.input_projection(x)], 1)
            tokens = tokens + self.sinusoids(torch.arange(x.shape[1] + 1, dtype=torch.float32))[None]
            encoded = self.encoder(tokens.transpose(0, 1))[1:].transpose(0, 1)  # [B, F, d], condition token dropped
            return self.output_projection(encoded)

    network = Network()
    missing = network.load_state_dict(stored["network"], strict=False)
    assert not missing.unexpected_keys and all("frequencies" in k for k in missing.missing_keys), missing
    network.eval()
    text = torch.randn(1, config["text_features"])
    both_text = torch.cat([text, torch.zeros_like(text)])
    with torch.no_grad():
        x = torch.randn(1, FRAMES, config["motion_features"])
        start = time.perf_counter()
        for i in range(STEPS):
            t = i / STEPS
            both = network(torch.cat([x, x]), torch.full((2,), t), both_text)
            guided = both[1:] + GUIDANCE * (both[:1] - both[1:])
            x = x + (guided - x) / (1.0 - t) / STEPS
        return time.perf_counter() - start


def train_phase(data: str, checkpoint: str, preset: str, threads: int) -> dict:
    """Samples per second over the training steps after the first (which also warms up)."""
    stamps = []

    def progress(report: dict) -> None:
        if report["phase"] == "generator":
            stamps.append(time.perf_counter())

    flowmotion.train(data, checkpoint, preset=preset, steps=TRAIN_STEPS, batch_size=TRAIN_BATCH, text_steps=1,
                     text_batch_size=8, threads=threads, progress=progress)
    return {"samples_per_second": (len(stamps) - 1) * TRAIN_BATCH / (stamps[-1] - stamps[0])}


def generate_phase(checkpoint: str, precision: str) -> dict:
    generator = flowmotion.Generator.load(checkpoint)
    generator.generate(PROMPT, seconds=FRAMES / 20, steps=2, precision=precision)  # warm-up
    start = time.perf_counter()
    generator.generate(PROMPT, seconds=FRAMES / 20, steps=STEPS, guidance=GUIDANCE, precision=precision)
    return {"seconds": time.perf_counter() - start}


def run_phase(*args: str) -> dict:
    """Runs `generation.py --phase ...` as a child; its JSON result plus its peak resident set in MB."""
    child = subprocess.Popen([sys.executable, __file__, "--phase", *args], stdout=subprocess.PIPE)
    output = child.stdout.read()
    _, status, usage = os.wait4(child.pid, 0)
    if status != 0:
        raise RuntimeError(f"benchmark phase {args} failed with status {status}")
    result = json.loads(output)
    result["peak_mb"] = usage.ru_maxrss / 1024  # ru_maxrss is in KiB on Linux
    return result


def child_main(phase: list[str], threads: int) -> int:
    flowmotion.runtime.set_threads(threads)
    name, *rest = phase
    if name == "train":
        allocator.reexec_with_tcmalloc()  # as `flowmotion train` does
        result = train_phase(rest[0], rest[1], rest[2], threads)
    elif name == "generate":
        result = generate_phase(rest[0], rest[1])
    else:
        result = {"seconds": eager_generate(Path(rest[0]), threads)}
    print(json.dumps(result))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["paper", "cpu"], choices=sorted(PRESETS))
    parser.add_argument("--threads", type=int, default=0, help="0 = all cores")
    parser.add_argument("--phase", nargs="+", help=argparse.SUPPRESS)  # a child's measurement
    args = parser.parse_args()
    if args.phase:
        return child_main(args.phase, args.threads)
    flowmotion.runtime.set_threads(args.threads)
    threads = flowmotion.runtime.threads()
    print(f"BLAS {flowmotion.runtime.loaded_blas()['kind']}, {threads} threads, "
          f"{FRAMES} frames, {STEPS} Euler steps, guidance {GUIDANCE}")
    header = ("preset", "C++ gen s", "C++ bf16 gen s", "eager gen s", "C++ GFLOP/s", "bf16 GFLOP/s", "eager GFLOP/s",
              "TFLOP", "train samples/s", "C++ gen peak MB", "bf16 gen peak MB", "eager gen peak MB",
              "train peak MB")
    print(" | ".join(header), flush=True)
    common = ["--threads", str(threads)]
    with tempfile.TemporaryDirectory() as scratch:
        data = str(write_dataset(Path(scratch) / "data"))
        for preset in args.presets:
            checkpoint = str(Path(scratch) / f"{preset}.pt")
            train = run_phase("train", data, checkpoint, preset, *common)
            cpp = run_phase("generate", checkpoint, "float32", *common)
            bfloat16 = run_phase("generate", checkpoint, "bfloat16", *common)
            eager = run_phase("eager", checkpoint, *common)
            flops = STEPS * matrix_flops(*PRESETS[preset])
            row = (cpp["seconds"], bfloat16["seconds"], eager["seconds"], flops / cpp["seconds"] / 1e9,
                   flops / bfloat16["seconds"] / 1e9, flops / eager["seconds"] / 1e9, flops / 1e12,
                   train["samples_per_second"], cpp["peak_mb"], bfloat16["peak_mb"], eager["peak_mb"],
                   train["peak_mb"])
            print(" | ".join([preset] + [f"{value:.3g}" for value in row]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
