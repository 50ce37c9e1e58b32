"""The training commands: train, export, fit-lengths."""

from __future__ import annotations

import argparse
import os

from .common import EXIT_FAILURE, EXIT_OK, Runner, training_progress


def add_train(subparsers) -> Runner:
    p = subparsers.add_parser("train", help="train a generator on a dataset in HumanML3D's layout")
    p.add_argument("data_dir", help="dataset directory (new_joint_vecs/, texts/, train.txt, Mean.npy, Std.npy)")
    p.add_argument("--out", required=True, help="checkpoint to write")
    p.add_argument("--preset", default="cpu", choices=("paper", "big", "cpu"))
    p.add_argument("--objective", default="target", choices=("target", "velocity", "diffusion"),
                   help="target (the paper's), velocity (MFM baseline) or diffusion (MDM-style DDPM baseline)")
    p.add_argument("--steps", type=int, default=10000)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--learning-rate", type=float, default=1e-4)
    p.add_argument("--decay-steps", type=int, default=0,
                   help="lower the learning rate linearly to 0 over the last N steps (0: constant)")
    p.add_argument("--ema-decay", type=float, default=0.0)
    p.add_argument("--precision", default="float32", choices=("float32", "bfloat16"),
                   help="arithmetic of the network's passes (bfloat16: float32 master weights)")
    p.add_argument("--text-steps", type=int, default=2000, help="text-encoder pre-training steps")
    p.add_argument("--text-batch-size", type=int, default=64, help="text-encoder pre-training batch size")
    p.add_argument("--text-encoder-from", help="reuse the frozen text encoder of this checkpoint (no pre-training)")
    p.add_argument("--init-from", help="start from this checkpoint's weights where names and shapes match "
                                       "(its text encoder too); a new run, not a resume")
    p.add_argument("--guidance-teacher", metavar="CHECKPOINT",
                   help="distil this checkpoint's classifier-free guidance into one pass: a copy of it that takes "
                        "the guidance scale as an input, trained towards its guided output (docs/training.md)")
    p.add_argument("--reflow-teacher", metavar="CHECKPOINT",
                   help="reflow this one-pass checkpoint for sampling in 1-4 steps: a copy of it trained towards "
                        "where its own sampler takes each noise (docs/training.md)")
    p.add_argument("--reflow-teacher-steps", type=int, default=10, metavar="N",
                   help="the Euler steps of the reflow teacher's sampler (default 10)")
    p.add_argument("--word-tokens", action="store_true",
                   help="condition on the text encoder's per-word features as well as the sentence embedding")
    p.add_argument("--checkpoint-every", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="CPU threads (0 = all cores)")
    p.add_argument("--resume", help="checkpoint to continue from")
    p.add_argument("--json", action="store_true", help="print the result as JSON, no progress bar")
    ranks = p.add_argument_group("data-parallel training (docs/training.md; default: torchrun's WORLD_SIZE, RANK, "
                                 "MASTER_ADDR, MASTER_PORT where set)")
    ranks.add_argument("--processes", type=int, help="run N ranks on this machine (each with cores/N threads)")
    ranks.add_argument("--world-size", type=int, help="number of ranks of the run")
    ranks.add_argument("--rank", type=int, default=0, help="this process's rank (0 writes the checkpoint and log)")
    ranks.add_argument("--master", default="127.0.0.1:29500", metavar="ADDR:PORT", help="where rank 0 hosts the store")
    ranks.add_argument("--interface", default=os.environ.get("GLOO_SOCKET_IFNAME"),
                       help="network interface for Gloo (default: $GLOO_SOCKET_IFNAME)")
    ranks.add_argument("--timeout", type=float, default=60.0,
                       help="seconds after which a dead, hung or unreachable rank ends every rank (default 60)")
    return _run_train


def _ranks_argv(argv: list[str]) -> list[str]:
    """The train command's arguments without --processes, for the ranks it starts."""
    start = argv.index("train") + 1
    out, skip = [], False
    for argument in argv[start:]:
        if skip or argument.startswith("--processes="):
            skip = False
        elif argument == "--processes":
            skip = True
        else:
            out.append(argument)
    return out


def _run_train(args: argparse.Namespace) -> int:
    import dataclasses
    import json
    import sys

    from ..train import Distributed, run_local_ranks, train

    if args.processes is not None:
        arguments = _ranks_argv(sys.argv)
        if args.threads == 0:
            arguments += ["--threads", str(max(1, (os.cpu_count() or 1) // args.processes))]
        return run_local_ranks(args.processes, arguments, timeout=args.timeout)
    if args.world_size is not None:
        distributed = Distributed(args.world_size, args.rank, args.master, args.interface, args.timeout)
    else:
        distributed = Distributed.from_environment()
        if distributed is not None:
            distributed = dataclasses.replace(distributed, timeout=args.timeout,
                                              interface=args.interface or distributed.interface)
    quiet = args.json or (distributed is not None and distributed.rank != 0)
    result = train(args.data_dir, args.out, preset=args.preset, objective=args.objective, steps=args.steps,
                   batch_size=args.batch_size, precision=args.precision, resume=args.resume,
                   learning_rate=args.learning_rate,
                   decay_steps=args.decay_steps, ema_decay=args.ema_decay, text_steps=args.text_steps,
                   text_batch_size=args.text_batch_size, text_encoder_from=args.text_encoder_from,
                   init_from=args.init_from, guidance_teacher=args.guidance_teacher,
                   reflow_teacher=args.reflow_teacher, reflow_teacher_steps=args.reflow_teacher_steps,
                   word_tokens=args.word_tokens,
                   checkpoint_every=args.checkpoint_every,
                   seed=args.seed, threads=args.threads, distributed=distributed,
                   progress=None if quiet else training_progress)
    if distributed is not None and distributed.rank != 0:
        return EXIT_FAILURE if result["cancelled"] else EXIT_OK
    if args.json:
        print(json.dumps(result))
    else:
        print(f"wrote {result['checkpoint']} after {result['step']} steps (last loss {result['last_loss']:.4f})")
    return EXIT_FAILURE if result["cancelled"] else EXIT_OK


def add_export(subparsers) -> Runner:
    p = subparsers.add_parser("export", help="write a generation-only copy of a checkpoint (no optimiser state)")
    p.add_argument("checkpoint")
    p.add_argument("--out", required=True)
    return _run_export


def _run_export(args: argparse.Namespace) -> int:
    from ..train import export_checkpoint

    export_checkpoint(args.checkpoint, args.out)
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1e6:.1f} MB)")
    return EXIT_OK


def add_fit_lengths(subparsers) -> Runner:
    p = subparsers.add_parser("fit-lengths", help="add a length estimator to a checkpoint: durations read from the "
                              "prompt's words, for prompts without one and the clauses of composed prompts")
    p.add_argument("checkpoint")
    p.add_argument("--data", required=True, help="the dataset the model was trained on (HumanML3D's layout)")
    p.add_argument("--out", help="checkpoint to write (default: over CHECKPOINT)")
    p.add_argument("--ridge", type=float, default=None, help="the regression's penalty on its weights (default 0.01)")
    p.add_argument("--json", action="store_true", help="print the fit's scores as JSON")
    return _run_fit_lengths


def _run_fit_lengths(args: argparse.Namespace) -> int:
    import json

    from ..train import fit_lengths

    ridge = {} if args.ridge is None else {"ridge": args.ridge}
    scores = fit_lengths(args.checkpoint, args.data, args.out, **ridge)
    if args.json:
        print(json.dumps(scores))
        return EXIT_OK
    print(f"wrote {args.out or args.checkpoint}")
    for split, score in scores.items():
        if score["captions"]:
            print(f"  {split}: {score['captions']} captions of one action, R^2 of log length {score['r_squared']:.3f}, "
                  f"median error {score['median_error_frames']:.1f} frames")
    return EXIT_OK
