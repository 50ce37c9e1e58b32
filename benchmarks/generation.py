"""Generation and training speed of the `paper` and `cpu` presets, C++ core against PyTorch eager.

Prints, first, this machine's matrix-multiply peak (torch.mm of the network's feed-forward shapes, in
float32 and bfloat16), then per preset and precision: seconds to generate one 6-second motion (120
frames, 100 Euler steps, guidance 2.5, so 100 network evaluations of a batch of 2) and per step, the
achieved GFLOP/s of its matrix work and its share of the peak, the same loop in PyTorch eager on the
same weights (torch.load of the checkpoint, the network written out in torch.nn), a plain
`torch.nn.TransformerEncoder` of the same width, depth, heads and feed-forward size under
`torch.inference_mode()` (the fastest eager form: batch-first, so its fused inference path runs), and
one motion at the sampler's defaults (10 steps) end to end, text to features. Then training samples
per second at batch 64 (steps after the first; under tcmalloc when installed, as `flowmotion train`
runs) beside the same float32 step in PyTorch eager (random data of the same shapes, under tcmalloc too), and the peak
memory of each phase. Each measurement runs in a child process of its own, so its
peak resident set (from wait4) is that phase's alone. The weights are untrained: speed does not depend
on them. `--no-training` trains one tiny step only, to have a checkpoint, and skips the training row.

    PYTHONPATH=python /usr/bin/python3 benchmarks/generation.py [--presets paper cpu] [--threads 2] [--no-training]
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
DEFAULT_STEPS = 10  # the add-on's Draft and the quality tables' "sampler defaults"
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


def precision_type(precision: str):
    import torch

    return {"float32": torch.float32, "bfloat16": torch.bfloat16}[precision]


def matmul_peak(checkpoint: Path, precision: str, threads: int) -> float:
    """GFLOP/s of torch.mm on the feed-forward's two shapes (a batch of 2 x (FRAMES + 1) tokens), best of 5."""
    import torch

    torch.set_num_threads(threads)
    config = torch.load(str(checkpoint))["config"]["network"]
    tokens, d, ff = 2 * (FRAMES + 1), config["width"], config["feedforward"]
    dtype = precision_type(precision)
    a, up, down = (torch.randn(shape, dtype=dtype) for shape in ((tokens, d), (d, ff), (ff, d)))
    repeats = 50
    best = math.inf
    with torch.inference_mode():
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(repeats):
                torch.mm(torch.mm(a, up), down)
            best = min(best, time.perf_counter() - start)
    return repeats * 2 * 2 * tokens * d * ff / best / 1e9


def eager_network(checkpoint: Path, dtype):
    """The checkpoint's generator network written out in torch.nn, with its weights; and its configuration."""
    import torch
    from torch import nn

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
            return torch.stack([torch.sin(angles), torch.cos(angles)], 2).reshape(positions.shape[0], d).to(dtype)

        def forward(self, x, t, text):
            condition = self.text_projection(text) + self.time_mlp(self.sinusoids(t * 1000.0))
            tokens = torch.cat([condition[:, None], self.input_projection(x)], 1)
            tokens = tokens + self.sinusoids(torch.arange(x.shape[1] + 1, dtype=torch.float32))[None]
            encoded = self.encoder(tokens.transpose(0, 1))[1:].transpose(0, 1)  # [B, F, d], condition token dropped
            return self.output_projection(encoded)

    network = Network()
    missing = network.load_state_dict(stored["network"], strict=False)
    assert not missing.unexpected_keys and all("frequencies" in k for k in missing.missing_keys), missing
    return network, config


def eager_generate(checkpoint: Path, precision: str, threads: int) -> float:
    """Seconds for the same sampling loop in PyTorch eager, loading the checkpoint's weights."""
    import torch

    torch.set_num_threads(threads)
    dtype = precision_type(precision)
    network, config = eager_network(checkpoint, dtype)
    network.eval().to(dtype)
    text = torch.randn(1, config["text_features"])
    both_text = torch.cat([text, torch.zeros_like(text)]).to(dtype)
    with torch.no_grad():
        x = torch.randn(1, FRAMES, config["motion_features"])
        start = time.perf_counter()
        for i in range(STEPS):
            t = i / STEPS
            both = network(torch.cat([x, x]).to(dtype), torch.full((2,), t), both_text).float()
            guided = both[1:] + GUIDANCE * (both[:1] - both[1:])
            x = x + (guided - x) / (1.0 - t) / STEPS
        return time.perf_counter() - start


def eager_train(checkpoint: Path, threads: int, steps: int, batch: int) -> dict:
    """Samples per second of the trainer's float32 step in PyTorch eager on the same network and batch
    (the corpus's 196-frame clips, the target objective's squared error, AdamW, gradient clipping at 1),
    over the steps after the first; the data are random, as the speed does not depend on them."""
    import torch

    torch.set_num_threads(threads)
    network, config = eager_network(checkpoint, torch.float32)
    network.train()
    optimizer = torch.optim.AdamW(network.parameters(), lr=1e-4, weight_decay=0.0)
    x1 = torch.randn(batch, 196, config["motion_features"])
    text = torch.randn(batch, config["text_features"])
    stamps = []
    for _ in range(steps):
        t = torch.rand(batch)
        x_t = (1 - t)[:, None, None] * torch.randn_like(x1) + t[:, None, None] * x1
        loss = ((network(x_t, t, text) - x1) ** 2).sum(-1).mean()
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(network.parameters(), 1.0)
        optimizer.step()
        stamps.append(time.perf_counter())
    seconds = stamps[-1] - stamps[0]
    return {"samples_per_second": (len(stamps) - 1) * batch / seconds if seconds > 0 else math.nan}


def plain_generate(checkpoint: Path, precision: str, threads: int) -> float:
    """Seconds for the sampling loop on a plain torch.nn.TransformerEncoder of the checkpoint's sizes
    (untrained, batch-first, under inference_mode) between the input and output projections."""
    import torch
    from torch import nn

    torch.set_num_threads(threads)
    config = torch.load(str(checkpoint))["config"]["network"]
    d, features = config["width"], config["motion_features"]
    dtype = precision_type(precision)
    layer = nn.TransformerEncoderLayer(d, config["heads"], config["feedforward"], config["dropout"], activation="gelu",
                                       batch_first=True)
    encoder = nn.TransformerEncoder(layer, config["layers"], enable_nested_tensor=False).eval().to(dtype)
    input_projection, output_projection = nn.Linear(features, d).to(dtype), nn.Linear(d, features).to(dtype)
    with torch.inference_mode():
        condition = torch.randn(2, 1, d, dtype=dtype)  # the condition token of both halves, fixed over the steps
        x = torch.randn(1, FRAMES, features)
        start = time.perf_counter()
        for i in range(STEPS):
            t = i / STEPS
            tokens = torch.cat([condition, input_projection(torch.cat([x, x]).to(dtype))], 1)  # [2, 1 + F, d]
            both = output_projection(encoder(tokens)[:, 1:]).float()
            guided = both[1:] + GUIDANCE * (both[:1] - both[1:])
            x = x + (guided - x) / (1.0 - t) / STEPS
        return time.perf_counter() - start


def train_phase(data: str, checkpoint: str, preset: str, threads: int, steps: int, batch: int) -> dict:
    """Samples per second over the training steps after the first (which also warms up)."""
    stamps = []

    def progress(report: dict) -> None:
        if report["phase"] == "generator":
            stamps.append(time.perf_counter())

    flowmotion.train(data, checkpoint, preset=preset, steps=steps, batch_size=batch, text_steps=1,
                     text_batch_size=8, threads=threads, progress=progress)
    seconds = stamps[-1] - stamps[0]
    return {"samples_per_second": (len(stamps) - 1) * batch / seconds if seconds > 0 else math.nan}


def generate_phase(checkpoint: str, precision: str) -> dict:
    """Seconds for one motion at STEPS Euler steps, and the best of 3 at the sampler's defaults (10 steps)."""
    generator = flowmotion.Generator.load(checkpoint)
    generator.generate(PROMPT, seconds=FRAMES / 20, steps=2, precision=precision)  # warm-up
    start = time.perf_counter()
    generator.generate(PROMPT, seconds=FRAMES / 20, steps=STEPS, guidance=GUIDANCE, precision=precision)
    seconds = time.perf_counter() - start
    defaults = math.inf
    for _ in range(3):
        start = time.perf_counter()
        generator.generate(PROMPT, seconds=FRAMES / 20, steps=DEFAULT_STEPS, precision=precision)
        defaults = min(defaults, time.perf_counter() - start)
    return {"seconds": seconds, "defaults_seconds": defaults}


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
        result = train_phase(rest[0], rest[1], rest[2], threads, int(rest[3]), int(rest[4]))
    elif name == "generate":
        result = generate_phase(rest[0], rest[1])
    elif name == "eager-train":
        allocator.reexec_with_tcmalloc()  # the same allocator as the core's training
        result = eager_train(Path(rest[0]), threads, int(rest[1]), int(rest[2]))
    elif name == "peak":
        result = {"gflops": matmul_peak(Path(rest[0]), rest[1], threads)}
    else:
        measure = {"eager": eager_generate, "plain": plain_generate}[name]
        result = {"seconds": measure(Path(rest[0]), rest[1], threads)}
    print(json.dumps(result))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["paper", "cpu"], choices=sorted(PRESETS))
    parser.add_argument("--threads", type=int, default=0, help="0 = all cores")
    parser.add_argument("--no-training", action="store_true", help="skip the training measurement")
    parser.add_argument("--phase", nargs="+", help=argparse.SUPPRESS)  # a child's measurement
    args = parser.parse_args()
    if args.phase:
        return child_main(args.phase, args.threads)
    flowmotion.runtime.set_threads(args.threads)
    threads = flowmotion.runtime.threads()
    print(f"BLAS {flowmotion.runtime.loaded_blas()['kind']}, {threads} threads, "
          f"{FRAMES} frames, {STEPS} Euler steps, guidance {GUIDANCE}; defaults: {DEFAULT_STEPS} steps")
    header = ("preset", "precision", "mm peak GFLOP/s", "C++ s", "C++ ms/step", "C++ GFLOP/s", "C++ % of peak",
              "eager s", "plain eager s", "plain / C++", f"C++ {DEFAULT_STEPS} steps s", "TFLOP", "C++ peak MB",
              "eager peak MB")
    print(" | ".join(header), flush=True)
    common = ["--threads", str(threads)]
    training = []
    with tempfile.TemporaryDirectory() as scratch:
        data = str(write_dataset(Path(scratch) / "data"))
        for preset in args.presets:
            checkpoint = str(Path(scratch) / f"{preset}.pt")
            steps, batch = (1, 2) if args.no_training else (TRAIN_STEPS, TRAIN_BATCH)
            train = run_phase("train", data, checkpoint, preset, str(steps), str(batch), *common)
            if not args.no_training:
                eager_train_run = run_phase("eager-train", checkpoint, str(steps), str(batch), *common)
                training.append((preset, train["samples_per_second"], train["peak_mb"],
                                 eager_train_run["samples_per_second"], eager_train_run["peak_mb"]))
            flops = STEPS * matrix_flops(*PRESETS[preset])
            for precision in ("float32", "bfloat16"):
                peak = run_phase("peak", checkpoint, precision, *common)["gflops"]
                cpp = run_phase("generate", checkpoint, precision, *common)
                eager = run_phase("eager", checkpoint, precision, *common)
                plain = run_phase("plain", checkpoint, precision, *common)
                gflops = flops / cpp["seconds"] / 1e9
                row = (peak, cpp["seconds"], 1000 * cpp["seconds"] / STEPS, gflops, 100 * gflops / peak,
                       eager["seconds"], plain["seconds"], plain["seconds"] / cpp["seconds"], cpp["defaults_seconds"],
                       flops / 1e12, cpp["peak_mb"], eager["peak_mb"])
                print(" | ".join([preset, precision] + [f"{value:.3g}" for value in row]), flush=True)
    if training:
        print(f"\npreset | train samples/s (batch {TRAIN_BATCH}) | train peak MB | eager train samples/s | "
              "eager train peak MB | C++ / eager")
        for preset, samples, peak_mb, eager_samples, eager_mb in training:
            print(f"{preset} | {samples:.3g} | {peak_mb:.3g} | {eager_samples:.3g} | {eager_mb:.3g} | "
                  f"{samples / eager_samples:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
