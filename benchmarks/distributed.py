"""Data-parallel training on this machine, and a model of scaling it out.

Measures, for a preset:
  * training samples/s of 1 rank with 1 and 2 threads, and of 2 and 4 ranks with 1 thread each
    (`flowmotion train --processes N` on 127.0.0.1, the text encoder reused so that the generator's
    steps are all that is timed), and with several ranks the time a step waits for communication
    after its backward pass (the all-reduce is overlapped with the backward pass; what is left);
  * the all-reduce cost of one step on its own: the generator's gradients (float32) in the trainer's
    buckets, summed by c10d's ProcessGroupGloo (the engine the trainer uses, driven here from
    torch.distributed) over 2 and 4 local ranks;
and models M machines of the measured 1-process speed joined by a ring all-reduce (each machine
sends and receives 2 (M - 1) / M of the gradient bytes per step) at 1 and 10 Gbit/s.

    PYTHONPATH=python python3 benchmarks/distributed.py --data CORPUS --preset cpu --steps 12
    PYTHONPATH=python python3 benchmarks/distributed.py --data CORPUS --layouts 2x1   # that row alone
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile

import flowmotion
from flowmotion import _native
from flowmotion.train import free_port

ALLREDUCE_SCRIPT = """
import sys, time, torch, torch.distributed as dist
rank, world, port, floats, bucket, repeats = map(int, sys.argv[1:])
dist.init_process_group("gloo", init_method=f"tcp://127.0.0.1:{port}", rank=rank, world_size=world)
buckets = [torch.ones(min(bucket, floats - start)) for start in range(0, floats, bucket)]
def step():
    for work in [dist.all_reduce(b, async_op=True) for b in buckets]:
        work.wait()
step()
dist.barrier()
start = time.perf_counter()
for _ in range(repeats):
    step()
if rank == 0:
    print((time.perf_counter() - start) / repeats)
"""

BUCKET_FLOATS = _native.model.gradient_bucket_bytes // 4
LAYOUTS = "1x1,1x2,2x1,4x1"  # ranks x threads


def train_speed(data, text_encoder, preset, steps, batch_size, ranks, threads, folder):
    """Samples/s and seconds a step waits for communication (rank 0's averages over the run's
    generator steps) of `ranks` local ranks, started by `flowmotion train --processes`."""
    out = os.path.join(folder, f"{preset}-{ranks}x{threads}.pt")
    command = [sys.executable, "-m", "flowmotion", "train", data, "--out", out, "--preset", preset, "--steps",
               str(steps), "--batch-size", str(batch_size), "--threads", str(threads), "--text-encoder-from",
               text_encoder, "--checkpoint-every", str(steps), "--json"]
    if ranks > 1:
        command += ["--processes", str(ranks), "--timeout", "600"]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    lines = [json.loads(line) for line in open(out + ".log.jsonl") if '"generator"' in line]
    return lines[-1]["samples_per_second"], lines[-1]["communication_seconds"], out


def allreduce_seconds(floats, world, repeats=5):
    port = free_port()
    processes = [subprocess.Popen([sys.executable, "-c", ALLREDUCE_SCRIPT, str(rank), str(world), str(port),
                                   str(floats), str(BUCKET_FLOATS), str(repeats)], stdout=subprocess.PIPE, text=True)
                 for rank in range(world)]
    outputs = [p.communicate()[0] for p in processes]
    if any(p.returncode != 0 for p in processes):
        raise SystemExit("the all-reduce benchmark failed")
    return float(outputs[0])


def ring_seconds(gradient_bytes, machines, gbit_per_second):
    """Bandwidth term of a ring all-reduce: 2 (M - 1) / M of the bytes through each machine's link."""
    return 2 * (machines - 1) / machines * gradient_bytes * 8 / (gbit_per_second * 1e9)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", required=True, help="a corpus (flowmotion synth --out CORPUS)")
    default_model = os.path.join(os.path.dirname(__file__), "..", "models", "flowmotion-default.pt")
    parser.add_argument("--text-encoder-from", default=default_model)
    parser.add_argument("--preset", default="cpu", choices=("cpu", "paper"))
    parser.add_argument("--steps", type=int, default=12)
    parser.add_argument("--batch-size", type=int, default=16, help="global batch")
    parser.add_argument("--machine-batch", type=int, default=64, help="per-machine batch of the scaling model")
    parser.add_argument("--layouts", default=LAYOUTS,
                        help=f"RANKSxTHREADS to train, comma-separated (default {LAYOUTS}); the all-reduce and "
                             "the scaling model follow only with all of them")
    args = parser.parse_args()
    layouts = [tuple(int(n) for n in layout.split("x")) for layout in args.layouts.split(",")]

    with tempfile.TemporaryDirectory() as folder:
        print(f"preset {args.preset}, global batch {args.batch_size}, {args.steps} steps, on {os.cpu_count()} cores")
        print(f"{'ranks x threads':>16} {'samples/s':>10} {'communication ms/step':>22}")
        speeds = {}
        for ranks, threads in layouts:
            speeds[ranks, threads], waited, checkpoint = train_speed(
                args.data, args.text_encoder_from, args.preset, args.steps, args.batch_size, ranks, threads, folder)
            print(f"{f'{ranks} x {threads}':>16} {speeds[ranks, threads]:>10.2f} {1000 * waited:>22.1f}")
        parameters = flowmotion.Generator.load(checkpoint).parameters
    if args.layouts != LAYOUTS:
        return
    gradient_bytes = 4 * parameters
    print(f"\ngenerator parameters {parameters:,}: {gradient_bytes / 2**20:.1f} MiB of float32 gradients a step")
    print(f"{'local ranks':>12} {'all-reduce ms/step':>19}")
    for world in (2, 4):
        print(f"{world:>12} {1000 * allreduce_seconds(parameters, world):>19.1f}")

    # The model: each machine computes its machine_batch at the measured speed of one 2-thread process
    # (this machine's cores), then all-reduces the gradients; latency and overlap are left out.
    compute = args.machine_batch / speeds[1, 2]
    print(f"\nscaling model: {args.machine_batch} samples per machine a step, {compute:.2f} s compute "
          f"(1 process x 2 threads, measured)")
    print(f"{'machines':>9} {'Gbit/s':>7} {'all-reduce s':>13} {'samples/s':>10} {'efficiency':>11}")
    for machines in (8, 16, 64):
        for bandwidth in (1, 10):
            communicate = ring_seconds(gradient_bytes, machines, bandwidth)
            samples = machines * args.machine_batch / (compute + communicate)
            efficiency = compute / (compute + communicate)
            print(f"{machines:>9} {bandwidth:>7} {communicate:>13.3f} {samples:>10.1f} {efficiency:>10.0%}")


if __name__ == "__main__":
    main()
