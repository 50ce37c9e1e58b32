"""The `flowmotion` command line (the package's only argument parser).

Each sub-command is a pair: `_add_NAME(subparsers)` declares its arguments, `_run_NAME(args)` calls the
package's API and returns the exit code. Exit codes: 0 success, 1 failure while running,
2 bad usage or bad input.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Callable, Sequence

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2

Runner = Callable[[argparse.Namespace], int]

# Commands whose large tensors make glibc's malloc slow: they re-execute under tcmalloc (allocator.py).
ALLOCATION_HEAVY_COMMANDS = frozenset({"train", "train-evaluator", "eval", "sweep"})


def _add_info(subparsers) -> Runner:
    subparsers.add_parser("info", help="print what the native core has loaded (BLAS, threads)")
    return _run_info


def _run_info(args: argparse.Namespace) -> int:
    from . import __version__, runtime

    blas = runtime.loaded_blas()
    print(f"flowmotion {__version__}, LibTorch {runtime.torch_version()}")
    print(f"BLAS: {blas['kind']} ({blas['library'] or 'not found'})")
    print(f"threads: {runtime.threads()}")
    return EXIT_OK


def _progress_bar(label: str, done: int, total: int, extra: str = "") -> None:
    width = 30
    filled = width * done // max(total, 1)
    end = "\n" if done >= total else ""
    print(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} {extra}", end=end, file=sys.stderr,
          flush=True)


def _training_progress(p: dict) -> None:
    eta = f"loss {p['loss']:.4f}  {p['samples_per_second']:.1f} samples/s  ETA {p['eta_seconds']:.0f} s"
    _progress_bar(p["phase"], p["step"], p["steps"], eta)


def _add_train(subparsers) -> Runner:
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
    p.add_argument("--word-tokens", action="store_true",
                   help="condition on the text encoder's per-word features as well as the sentence embedding")
    p.add_argument("--still-padding", type=float, default=0.0, metavar="P",
                   help="with probability P lengthen a training sample by holding its first and last poses still, "
                        "so that the length stops telling how often an action repeats (0: off)")
    p.add_argument("--checkpoint-every", type=int, default=1000)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=0, help="CPU threads (0 = all cores)")
    p.add_argument("--resume", help="checkpoint to continue from")
    p.add_argument("--json", action="store_true", help="print the result as JSON, no progress bar")
    return _run_train


def _run_train(args: argparse.Namespace) -> int:
    import json

    from .train import train

    result = train(args.data_dir, args.out, preset=args.preset, objective=args.objective, steps=args.steps,
                   batch_size=args.batch_size, precision=args.precision, resume=args.resume, learning_rate=args.learning_rate,
                   decay_steps=args.decay_steps, ema_decay=args.ema_decay, text_steps=args.text_steps,
                   text_batch_size=args.text_batch_size, text_encoder_from=args.text_encoder_from,
                   init_from=args.init_from, word_tokens=args.word_tokens, still_padding=args.still_padding,
                   checkpoint_every=args.checkpoint_every,
                   seed=args.seed, threads=args.threads, progress=None if args.json else _training_progress)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"wrote {result['checkpoint']} after {result['step']} steps (last loss {result['last_loss']:.4f})")
    return EXIT_FAILURE if result["cancelled"] else EXIT_OK


def _add_export(subparsers) -> Runner:
    p = subparsers.add_parser("export", help="write a generation-only copy of a checkpoint (no optimiser state)")
    p.add_argument("checkpoint")
    p.add_argument("--out", required=True)
    return _run_export


def _run_export(args: argparse.Namespace) -> int:
    from .train import export_checkpoint

    export_checkpoint(args.checkpoint, args.out)
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1e6:.1f} MB)")
    return EXIT_OK


def _add_fit_lengths(subparsers) -> Runner:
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

    from .train import fit_lengths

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


def _add_generate(subparsers) -> Runner:
    p = subparsers.add_parser("generate", help="generate motion from a text prompt with a trained checkpoint")
    p.add_argument("prompt")
    p.add_argument("--model", required=True, help="checkpoint written by `flowmotion train`")
    p.add_argument("--out", required=True,
                   help="file to write: .npy (features), .bvh, .exr or results.npy; with -n > 1, NAME_i.EXT")
    p.add_argument("--seconds", type=float,
                   help="duration (default: the one the prompt's words imply, where the checkpoint has a length "
                        "estimator; 6 s otherwise)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--guidance", type=float, default=2.5)
    p.add_argument("--steps", type=int, help="solver steps (default: 100; ddim 50; ddpm takes exactly 1000)")
    p.add_argument("--solver", choices=("euler", "midpoint", "heun", "ddpm", "ddim"),
                   help="euler (default), midpoint, heun for flow checkpoints; ddim (default), ddpm for diffusion")
    p.add_argument("-n", type=int, default=1, help="motions to generate")
    p.add_argument("--precision", default="float32", choices=("float32", "bfloat16"),
                   help="the network's arithmetic (bfloat16: faster on AVX-512-BF16 CPUs)")
    p.add_argument("--no-compose", dest="compose", action="store_false",
                   help="generate a prompt of several actions as one sentence, not clause by clause")
    p.add_argument("--smoothing", type=float, default=None,
                   help="sigma in frames of the output's Gaussian over time (default: the sampler's; 0: none)")
    p.add_argument("--time-exponent", type=float,
                   help="flow solvers' time grid (i / steps)^P (default: the sampler's, 2; 1: uniform)")
    p.add_argument("--json", action="store_true", help="print what was written as JSON, no progress bar")
    return _run_generate


def _run_generate(args: argparse.Namespace) -> int:
    import json

    from .generate import DEFAULT_SMOOTHING, Generator

    generator = Generator.load(args.model)
    progress = None if args.json else (lambda done, total: _progress_bar("generate", done, total))
    motions = generator.generate(args.prompt, seconds=args.seconds, seed=args.seed, guidance=args.guidance,
                                 steps=args.steps, solver=args.solver, n=args.n, progress=progress,
                                 precision=args.precision, compose=args.compose,
                                 smoothing=DEFAULT_SMOOTHING if args.smoothing is None else args.smoothing,
                                 time_exponent=args.time_exponent)
    stem, extension = os.path.splitext(args.out)
    written = []
    for i, motion in enumerate(motions):
        path = args.out if len(motions) == 1 else f"{stem}_{i}{extension}"
        motion.save(path)
        written.append({"path": path, "prompt": motion.prompt, "seed": motion.seed,
                        "frames": int(motion.features.shape[0]), "fps": motion.fps, "clauses": list(motion.clauses)})
    if args.json:
        print(json.dumps(written))
    else:
        for item in written:
            clauses = item["clauses"]
            composed = f"; {len(clauses)} clauses: " + " | ".join(clauses) if len(clauses) > 1 else ""
            print(f"wrote {item['path']} ({item['frames']} frames at {item['fps']} fps, seed {item['seed']}{composed})")
    return EXIT_OK


def _add_demo(subparsers) -> Runner:
    parser = subparsers.add_parser(
        "demo", help="run the motion core end to end on the reference clip (BVH, EXR, NPY files)")
    parser.add_argument("--out", default="demo", help="folder that receives the files (default: demo)")
    parser.add_argument("--reference", default=os.environ.get("FLOWMOTION_REFERENCE_DATA"),
                        help="HumanML3D reference folder (default: $FLOWMOTION_REFERENCE_DATA)")
    return _run_demo


def _run_demo(args: argparse.Namespace) -> int:
    from .demo import run_reference_demo

    if not args.reference:
        raise ValueError("no reference data: pass --reference DIR or set FLOWMOTION_REFERENCE_DATA")
    report = run_reference_demo(args.reference, args.out)
    print(report.format())
    return EXIT_OK


def _add_synth(subparsers) -> Runner:
    parser = subparsers.add_parser(
        "synth", help="write a procedural text-labelled motion corpus in HumanML3D's layout")
    parser.add_argument("--clips", type=int, default=1000, help="number of clips (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    parser.add_argument("--threads", type=int, default=2, help="worker threads (default 2)")
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    return _run_synth


def _run_synth(args: argparse.Namespace) -> int:
    from . import corpus

    summary = corpus.synthesize(args.out, clips=args.clips, seed=args.seed, threads=args.threads)
    print(f"wrote {summary['clips']} clips ({summary['frames']} frames) to {args.out} in "
          f"{summary['seconds']:.1f} s ({summary['clips'] / max(summary['seconds'], 1e-9):.0f} clips/s); "
          f"train {summary['train']}, val {summary['val']}, test {summary['test']}")
    return EXIT_OK


def _add_corpus_stats(subparsers) -> Runner:
    parser = subparsers.add_parser(
        "corpus-stats", help="plausibility report of a HumanML3D-layout directory")
    parser.add_argument("data_dir", help="directory holding new_joints/")
    parser.add_argument("--fps", type=float, default=20.0, help="frame rate (default 20)")
    parser.add_argument("--reference", help="a second directory (e.g. converted real motion "
                        "capture) whose jitter the corpus must stay within a factor 2 of")
    return _run_corpus_stats


def _run_corpus_stats(args: argparse.Namespace) -> int:
    from . import corpus

    report = corpus.corpus_stats(args.data_dir, fps=args.fps)
    rows = [
        ("clips", f"{report['clips']}", ""),
        ("frames", f"{report['frames']}", ""),
        ("clips with NaN", f"{report['clips_with_nan']}", "0"),
        ("max floor penetration", f"{report['max_floor_penetration'] * 100:.2f} cm", "<= 1 cm"),
        ("frames below floor > 1 cm", f"{report['frames_below_floor'] * 100:.3f} %", ""),
        ("stance phases", f"{report['stance_phases']}", ""),
        ("stance slide mean", f"{report['slide_mean'] * 100:.2f} cm", "< 1 cm"),
        ("stance slide 95th percentile", f"{report['slide_p95'] * 100:.2f} cm", ""),
        ("stance slide max", f"{report['slide_max'] * 100:.2f} cm", ""),
        ("stance phases sliding > 1 cm", f"{report['slides_over_tolerance'] * 100:.2f} %", ""),
        ("frames beyond joint limits", f"{report['frames_beyond_limits'] * 100:.3f} %", ""),
        ("jitter", f"{report['jitter']:.1f} m/s^3", ""),
    ]
    failed = (report["clips_with_nan"] > 0 or report["max_floor_penetration"] > 0.01
              or report["slide_mean"] >= 0.01)
    if args.reference:
        reference = corpus.corpus_stats(args.reference, fps=args.fps)
        ratio = report["jitter"] / max(reference["jitter"], 1e-9)
        rows.append(("reference jitter", f"{reference['jitter']:.1f} m/s^3", ""))
        rows.append(("jitter / reference", f"{ratio:.2f}", "0.5 .. 2"))
        failed = failed or not 0.5 <= ratio <= 2.0
    width = max(len(name) for name, _, _ in rows)
    print(f"plausibility of {args.data_dir}")
    for name, value, bar in rows:
        print(f"  {name:<{width}}  {value:>14}  {bar}")
    print("result: " + ("FAIL" if failed else "pass"))
    return EXIT_FAILURE if failed else EXIT_OK


def _add_import_bvh(subparsers) -> Runner:
    parser = subparsers.add_parser(
        "import-bvh", help="convert BVH motion capture into a HumanML3D-layout directory")
    parser.add_argument("files", nargs="+", help="BVH files")
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    parser.add_argument("--mapping", help="joint mapping: a preset (cmu, mixamo, biovision) or a "
                        "mapping file; detected from the joint names when omitted")
    parser.add_argument("--fps", type=float, default=20.0, help="output frame rate (default 20)")
    texts = parser.add_mutually_exclusive_group()
    texts.add_argument("--captions", help="text file: one caption a line, for every imported take")
    texts.add_argument("--segments", help="text file: `START END caption` a line (seconds), cutting "
                       "the one input take into several clips")
    return _run_import_bvh


def _caption_line(caption: str) -> str:
    # Imported captions carry no grammar of ours: their words are tagged X (unknown part of speech).
    words = [w.strip(".,;:!?\"'()").lower() for w in caption.split()]
    return caption + "#" + " ".join(f"{w}/X" for w in words if w) + "#0.0#0.0"


def _read_lines(path: str) -> list[str]:
    with open(path, encoding="utf-8") as f:
        return [line.strip() for line in f if line.strip() and not line.lstrip().startswith("#")]


def _run_import_bvh(args: argparse.Namespace) -> int:
    import numpy as np

    from . import corpus, features, io

    captions = _read_lines(args.captions) if args.captions else []
    segments = []
    if args.segments:
        if len(args.files) != 1:
            raise ValueError("--segments cuts one take: give exactly one BVH file")
        for number, line in enumerate(_read_lines(args.segments), 1):
            parts = line.split(maxsplit=2)
            try:
                start, end = float(parts[0]), float(parts[1])
            except (ValueError, IndexError):
                raise ValueError(f"{args.segments}:{number}: expected `START END caption`") from None
            if len(parts) < 3 or not 0 <= start < end:
                raise ValueError(f"{args.segments}:{number}: expected `START END caption` with "
                                 "0 <= START < END")
            segments.append((start, end, parts[2]))
    for sub in ("new_joints", "new_joint_vecs", "texts"):
        os.makedirs(os.path.join(args.out, sub), exist_ok=True)
    written = []
    for path in args.files:
        joints, mapping = corpus.import_bvh(path, mapping=args.mapping, fps=args.fps)
        stem = os.path.splitext(os.path.basename(path))[0]
        pieces = [(stem, joints, captions)]
        if segments:
            pieces = []
            for k, (start, end, caption) in enumerate(segments):
                first, last = int(round(start * args.fps)), min(int(round(end * args.fps)), len(joints) - 1)
                if last - first < 1:
                    raise ValueError(f"{args.segments}: segment {k + 1} ({start}-{end} s) lies outside "
                                     f"the {len(joints) / args.fps:.1f} s take")
                pieces.append((f"{stem}_{k:02d}", joints[first:last + 1], [caption]))
        for clip_id, clip, texts in pieces:
            io.write_npy(os.path.join(args.out, "new_joints", clip_id + ".npy"), np.asarray(clip))
            io.write_npy(os.path.join(args.out, "new_joint_vecs", clip_id + ".npy"), features.extract(clip))
            with open(os.path.join(args.out, "texts", clip_id + ".txt"), "w", encoding="utf-8") as f:
                f.writelines(_caption_line(c) + "\n" for c in texts)
            written.append(clip_id)
        print(f"{path}: mapping {mapping}, {len(joints)} frames at {args.fps:g} fps -> "
              f"{len(pieces)} clip(s)")
    with open(os.path.join(args.out, "all.txt"), "a", encoding="utf-8") as f:
        f.writelines(clip_id + "\n" for clip_id in written)
    return EXIT_OK


def _add_train_evaluator(subparsers) -> Runner:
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

    from .evaluator import train_evaluator

    result = train_evaluator(args.data_dir, args.out, steps=args.steps, batch_size=args.batch_size,
                             learning_rate=args.learning_rate, seed=args.seed, threads=args.threads,
                             progress=None if args.json else _training_progress)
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


def _protocol(args: argparse.Namespace):
    from . import evaluate

    base = evaluate.QUICK if args.quick else evaluate.Protocol()
    return evaluate.with_overrides(base, replications=args.replications, samples=args.samples, steps=args.steps,
                                   guidance=args.guidance, solver=args.solver, seed=args.seed,
                                   compose=args.compose, smoothing=args.smoothing,
                                   time_exponent=args.time_exponent)


def _evaluation_progress():
    import time

    start = time.monotonic()

    def progress(done: float, total: int, what: str) -> None:
        elapsed = time.monotonic() - start
        eta = f"ETA {elapsed / done * (total - done):.0f} s" if done > 0 else "ETA ?"
        _progress_bar("eval", int(done), total, f"{eta}  {what}")

    return progress


def _print_written(paths) -> None:
    for path in paths:
        print(f"wrote {path}")


def _add_eval(subparsers) -> Runner:
    p = subparsers.add_parser("eval", help="evaluate generator checkpoints with the literature's protocol "
                              "(Table 1 layout, Markdown, JSON and a FID-Jitter plot)")
    p.add_argument("checkpoints", nargs="+", metavar="CKPT", help="generator checkpoints")
    _add_protocol_arguments(p)
    p.add_argument("--out", default="eval", help="folder for table.md, table.json, table_fid_jitter.png")
    return _run_eval


def _run_eval(args: argparse.Namespace) -> int:
    from . import eval_report, evaluate

    protocol = _protocol(args)
    result = evaluate.evaluate(evaluate.variants_for(args.checkpoints, protocol), args.evaluator, args.data,
                               split=args.split, protocol=protocol, progress=_evaluation_progress())
    paths = eval_report.write_report(result, args.out, "table", "Evaluation")
    print(eval_report.markdown_table(result, "Evaluation"))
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


def _add_sweep(subparsers) -> Runner:
    p = subparsers.add_parser("sweep", help="evaluate one checkpoint over solver steps and/or guidance scales "
                              "(tables and PNG plots)")
    p.add_argument("checkpoint", metavar="CKPT")
    _add_protocol_arguments(p)
    p.add_argument("--steps-list", type=lambda t: _number_list(t, int), help="e.g. 1,2,5,10,20,50,100")
    p.add_argument("--guidance-list", type=lambda t: _number_list(t, float), help="e.g. 0.5,1,1.5,...,5")
    p.add_argument("--out", default="sweep", help="folder for sweep_steps.* and sweep_guidance.*")
    return _run_sweep


def _run_sweep(args: argparse.Namespace) -> int:
    from . import eval_report, evaluate

    if not args.steps_list and not args.guidance_list:
        raise ValueError("give --steps-list, --guidance-list or both")
    protocol = _protocol(args)
    steps = [evaluate.Variant(f"steps={s}", args.checkpoint, s, protocol.guidance) for s in args.steps_list or []]
    guidance = [evaluate.Variant(f"guidance={g:g}", args.checkpoint, protocol.steps, g)
                for g in args.guidance_list or []]
    # The setting both sweeps hold (the protocol's steps and guidance) is evaluated once, for both tables.
    evaluated = {}
    for variant in steps + guidance:
        evaluated.setdefault((variant.steps, variant.guidance), variant)
    result = evaluate.evaluate(list(evaluated.values()), args.evaluator, args.data, split=args.split,
                               protocol=protocol, progress=_evaluation_progress())
    paths = []
    for parameter, variants in (("steps", steps), ("guidance", guidance)):
        if variants:
            subset = eval_report.sweep_subset(
                result, {v.label: evaluated[(v.steps, v.guidance)].label for v in variants})
            paths += eval_report.write_report(subset, args.out, f"sweep_{parameter}", f"{parameter} sweep",
                                              sweep=parameter)
            print(eval_report.markdown_table(subset, f"{parameter} sweep"))
    _print_written(paths)
    return EXIT_OK


# Order is the order of `flowmotion --help`.
COMMANDS = (_add_info, _add_demo, _add_synth, _add_corpus_stats, _add_import_bvh, _add_train, _add_export,
            _add_fit_lengths, _add_generate, _add_train_evaluator, _add_eval, _add_sweep)


def build_parser() -> tuple[argparse.ArgumentParser, dict[str, Runner]]:
    parser = argparse.ArgumentParser(prog="flowmotion", description=__doc__.splitlines()[0])
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    runners: dict[str, Runner] = {}
    for add in COMMANDS:
        before = set(subparsers.choices)
        runner = add(subparsers)
        (name,) = set(subparsers.choices) - before
        runners[name] = runner
    return parser, runners


def main(argv: Sequence[str] | None = None) -> int:
    parser, runners = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    if argv is None and args.command in ALLOCATION_HEAVY_COMMANDS:  # a real command line, not a caller's list
        from .allocator import reexec_with_tcmalloc

        reexec_with_tcmalloc()
    try:
        return runners[args.command](args)
    except (ValueError, TypeError) as error:
        print(f"flowmotion {args.command}: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:
        print(f"flowmotion {args.command}: error: {error}", file=sys.stderr)
        return EXIT_FAILURE
    except KeyboardInterrupt:
        print(f"flowmotion {args.command}: interrupted", file=sys.stderr)
        return 130
