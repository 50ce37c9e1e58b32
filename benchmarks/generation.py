"""Generation and training speed of the `paper` and `cpu` presets, C++ core against PyTorch eager.

Prints a table: seconds to generate one 6-second motion (120 frames, 100 Euler steps, guidance 2.5,
so 100 network evaluations of a batch of 2) in float32 and with the network in bfloat16, the achieved
GFLOP/s of its matrix work, training samples
per second at batch 64, and peak memory (resident set, sampled) of each phase. The PyTorch-eager
column runs the same weights (torch.load of the checkpoint) through torch.nn in a Python loop.
The weights are untrained: speed does not depend on them.

    PYTHONPATH=python /usr/bin/python3 benchmarks/generation.py [--presets paper cpu] [--threads 2]
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

import flowmotion

FRAMES = 120
STEPS = 100
GUIDANCE = 2.5
TRAIN_BATCH = 64
TRAIN_STEPS = 3
PROMPT = "a person walks forward"


class PeakMemory:
    """Samples this process's resident set every 10 ms while active; reports the peak in MB."""

    def __init__(self):
        self.peak = 0
        self._stop = threading.Event()

    @staticmethod
    def _rss() -> int:
        with open("/proc/self/statm") as statm:
            return int(statm.read().split()[1]) * resource.getpagesize()

    def __enter__(self):
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        return self

    def _run(self):
        while not self._stop.is_set():
            self.peak = max(self.peak, self._rss())
            time.sleep(0.01)

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    @property
    def megabytes(self) -> float:
        return self.peak / 2**20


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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--presets", nargs="+", default=["paper", "cpu"])
    parser.add_argument("--threads", type=int, default=0, help="0 = all cores")
    args = parser.parse_args()
    flowmotion.runtime.set_threads(args.threads)
    threads = flowmotion.runtime.threads()
    presets = {"paper": (512, 8, 1024), "big": (512, 8, 2048), "cpu": (256, 4, 1024)}
    print(f"BLAS {flowmotion.runtime.loaded_blas()['kind']}, {threads} threads, "
          f"{FRAMES} frames, {STEPS} Euler steps, guidance {GUIDANCE}")
    header = ("preset", "C++ gen s", "C++ bf16 gen s", "eager gen s", "C++ GFLOP/s", "bf16 GFLOP/s", "TFLOP",
              "train samples/s*", "gen peak MB", "train peak MB")
    print(" | ".join(header), flush=True)
    with tempfile.TemporaryDirectory() as scratch:
        data = write_dataset(Path(scratch) / "data")
        for preset in args.presets:
            checkpoint = Path(scratch) / f"{preset}.pt"
            with PeakMemory() as train_memory:
                start = time.perf_counter()
                flowmotion.train(data, checkpoint, preset=preset, steps=TRAIN_STEPS, batch_size=TRAIN_BATCH,
                                 text_steps=1, text_batch_size=8, threads=threads)
                train_seconds = time.perf_counter() - start
            generator = flowmotion.Generator.load(checkpoint)
            generator.generate(PROMPT, seconds=FRAMES / 20, steps=2)  # warm-up
            with PeakMemory() as generate_memory:
                start = time.perf_counter()
                generator.generate(PROMPT, seconds=FRAMES / 20, steps=STEPS, guidance=GUIDANCE)
                cpp_seconds = time.perf_counter() - start
            generator.generate(PROMPT, seconds=FRAMES / 20, steps=2, precision="bfloat16")  # makes the copy
            start = time.perf_counter()
            generator.generate(PROMPT, seconds=FRAMES / 20, steps=STEPS, guidance=GUIDANCE, precision="bfloat16")
            bfloat16_seconds = time.perf_counter() - start
            eager_seconds = eager_generate(checkpoint, threads)
            flops = STEPS * matrix_flops(*presets[preset])
            row = (cpp_seconds, bfloat16_seconds, eager_seconds, flops / cpp_seconds / 1e9,
                   flops / bfloat16_seconds / 1e9, flops / 1e12,
                   TRAIN_STEPS * TRAIN_BATCH / train_seconds, generate_memory.megabytes, train_memory.megabytes)
            print(" | ".join([preset] + [f"{value:.3g}" for value in row]), flush=True)
    print("* includes loading the dataset and one text pre-training step; run longer for a steady figure")
    return 0


if __name__ == "__main__":
    sys.exit(main())
