"""The evaluation commands: train-evaluator, eval, sweep."""

from __future__ import annotations

import argparse

from .common import EXIT_FAILURE, EXIT_OK, Runner, progress_bar, training_progress


def add_train_evaluator(subparsers) -> Runner:
    p = subparsers.add_parser("train-evaluator",
                              help="train the evaluation protocol's text and motion encoders on a dataset")
    p.add_argument("data_dir", help="dataset directory in HumanML3D's layout (trains on train.txt)")
    p.add_argument("--out", required=True, help="evaluator checkpoint to write")
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--learning-rate", type=float, default=1e-3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="CPU threads (0 = all cores)")
    p.add_argument("--json", action="store_true", help="print the result as JSON, no progress bar")
    return _run_train_evaluator


def _run_train_evaluator(args: argparse.Namespace) -> int:
    import json

    from ..evaluation import train_evaluator

    result = train_evaluator(args.data_dir, args.out, steps=args.steps, batch_size=args.batch_size,
                             learning_rate=args.learning_rate, seed=args.seed, threads=args.threads,
                             progress=None if args.json else training_progress)
    if args.json:
        print(json.dumps(result))
        return EXIT_FAILURE if result["cancelled"] else EXIT_OK
    print(f"wrote {result['checkpoint']} after {result['step']} steps (last loss {result['last_loss']:.4f})")
    r = result["validation_r_precision"]
    print("validation R-precision: " + ("not measured (val split under 32 items)" if r is None else
                                        f"top 1 {r[0]:.3f}, top 2 {r[1]:.3f}, top 3 {r[2]:.3f} (chance 1/32)"))
    return EXIT_FAILURE if result["cancelled"] else EXIT_OK


def _add_protocol_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--evaluator", required=True, help="evaluator checkpoint (`flowmotion train-evaluator`)")
    p.add_argument("--data", required=True, help="dataset directory in HumanML3D's layout")
    p.add_argument("--split", default="test")
    p.add_argument("--quick", action="store_true",
                   help="fewer replications, texts, MultiModality generations and solver steps (marked QUICK)")
    p.add_argument("--replications", type=int, help="default 20 (3 with --quick)")
    p.add_argument("--samples", type=int, help="texts per replication (default 1000; 32 with --quick)")
    p.add_argument("--steps", type=int, help="solver steps (default 100; 10 with --quick)")
    p.add_argument("--guidance", type=float, help="classifier-free guidance scale (default 2.5)")
    p.add_argument("--solver", choices=("euler", "midpoint", "heun", "ddpm", "ddim"),
                   help="default: euler for flow checkpoints, ddim for diffusion ones")
    p.add_argument("--seed", type=int)
    p.add_argument("--no-compose", dest="compose", action="store_false", default=None,
                   help="generate prompts of several actions as one sentence, not clause by clause")
    p.add_argument("--smoothing", type=float,
                   help="sigma in frames of the output's Gaussian over time (default: the sampler's; 0: none)")
    p.add_argument("--time-exponent", type=float,
                   help="flow checkpoints' solver time grid (i / steps)^P (default: the sampler's, 2; 1: uniform)")
    p.add_argument("--precision", choices=("float32", "bfloat16"),
                   help="the network's arithmetic (default float32; the solver's stays float32)")


def _protocol(args: argparse.Namespace):
    from .. import evaluation

    base = evaluation.QUICK if args.quick else evaluation.Protocol()
    return evaluation.with_overrides(base, replications=args.replications, samples=args.samples, steps=args.steps,
                                     guidance=args.guidance, solver=args.solver, seed=args.seed,
                                     compose=args.compose, smoothing=args.smoothing,
                                     time_exponent=args.time_exponent, precision=args.precision)


def _evaluation_progress():
    import time

    start = time.monotonic()

    def progress(done: float, total: int, what: str) -> None:
        elapsed = time.monotonic() - start
        eta = f"ETA {elapsed / done * (total - done):.0f} s" if done > 0 else "ETA ?"
        progress_bar("eval", int(done), total, f"{eta}  {what}")

    return progress


def _print_written(paths) -> None:
    for path in paths:
        print(f"wrote {path}")


def add_eval(subparsers) -> Runner:
    p = subparsers.add_parser("eval", help="evaluate generator checkpoints with the literature's protocol "
                              "(Table 1 layout, Markdown, JSON and a FID-Jitter plot)")
    p.add_argument("checkpoints", nargs="+", metavar="CKPT", help="generator checkpoints")
    _add_protocol_arguments(p)
    p.add_argument("--out", default="eval", help="folder for table.md, table.json, table_fid_jitter.png")
    return _run_eval


def _run_eval(args: argparse.Namespace) -> int:
    from .. import evaluation

    protocol = _protocol(args)
    result = evaluation.evaluate(evaluation.variants_for(args.checkpoints, protocol), args.evaluator, args.data,
                                 split=args.split, protocol=protocol, progress=_evaluation_progress())
    paths = evaluation.write_report(result, args.out, "table", "Evaluation")
    print(evaluation.markdown_table(result, "Evaluation"))
    _print_written(paths)
    return EXIT_OK


def _number_list(text: str, kind):
    try:
        values = [kind(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one value")
    return values


def add_sweep(subparsers) -> Runner:
    p = subparsers.add_parser("sweep", help="evaluate one checkpoint over solver steps and/or guidance scales "
                              "(tables and PNG plots)")
    p.add_argument("checkpoint", metavar="CKPT")
    _add_protocol_arguments(p)
    p.add_argument("--steps-list", type=lambda t: _number_list(t, int), help="e.g. 1,2,5,10,20,50,100")
    p.add_argument("--guidance-list", type=lambda t: _number_list(t, float), help="e.g. 0.5,1,1.5,...,5")
    p.add_argument("--out", default="sweep", help="folder for sweep_steps.* and sweep_guidance.*")
    return _run_sweep


def _run_sweep(args: argparse.Namespace) -> int:
    from .. import evaluation

    if not args.steps_list and not args.guidance_list:
        raise ValueError("give --steps-list, --guidance-list or both")
    protocol = _protocol(args)
    steps = [evaluation.Variant(f"steps={s}", args.checkpoint, s, protocol.guidance) for s in args.steps_list or []]
    guidance = [evaluation.Variant(f"guidance={g:g}", args.checkpoint, protocol.steps, g)
                for g in args.guidance_list or []]
    # The setting both sweeps hold (the protocol's steps and guidance) is evaluated once, for both tables.
    evaluated = {}
    for variant in steps + guidance:
        evaluated.setdefault((variant.steps, variant.guidance), variant)
    result = evaluation.evaluate(list(evaluated.values()), args.evaluator, args.data, split=args.split,
                                 protocol=protocol, progress=_evaluation_progress())
    paths = []
    for parameter, variants in (("steps", steps), ("guidance", guidance)):
        if variants:
            subset = evaluation.sweep_subset(
                result, {v.label: evaluated[(v.steps, v.guidance)].label for v in variants})
            paths += evaluation.write_report(subset, args.out, f"sweep_{parameter}", f"{parameter} sweep",
                                             sweep=parameter)
            print(evaluation.markdown_table(subset, f"{parameter} sweep"))
    _print_written(paths)
    return EXIT_OK
