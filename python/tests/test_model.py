"""flowmotion.train, flowmotion.Generator and the train/generate commands, on a tiny dataset."""

from __future__ import annotations

import json
import os
import re
import threading

import numpy as np
import pytest

import flowmotion
from flowmotion import cli
from flowmotion.generate import DEFAULT_TIME_EXPONENT

CAPTIONS = ["a person walks forward", "someone jumps high", "the man waves", "a woman kicks"]
TINY = dict(width=16, layers=1, heads=2, feedforward=32, text_width=16, text_layers=1, text_heads=2,
            text_feedforward=32, text_embedding=8, text_max_tokens=8, text_steps=3, text_batch_size=4, threads=1)


def write_dataset(root):
    (root / "new_joint_vecs").mkdir(parents=True)
    (root / "texts").mkdir()
    np.save(root / "Mean.npy", np.zeros(263, np.float32))
    np.save(root / "Std.npy", np.ones(263, np.float32))
    frames = np.arange(40)[:, None]
    for clip, caption in enumerate(CAPTIONS):
        motion = np.sin(0.15 * frames * (1 + clip) + 0.7 * np.arange(263)[None, :]).astype(np.float32)
        np.save(root / "new_joint_vecs" / f"c{clip}.npy", motion)
        (root / "texts" / f"c{clip}.txt").write_text(f"{caption}#a/DET person/NOUN#0.0#0.0\n")
    (root / "train.txt").write_text("".join(f"c{clip}\n" for clip in range(len(CAPTIONS))))
    return root


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    root = tmp_path_factory.mktemp("model")
    data = write_dataset(root / "data")
    steps_seen = []
    result = flowmotion.train(data, root / "tiny.pt", steps=3, batch_size=4, progress=steps_seen.append, **TINY)
    assert result["step"] == 3 and not result["cancelled"]
    assert [p["step"] for p in steps_seen if p["phase"] == "generator"] == [1, 2, 3]
    return root / "tiny.pt"


def test_generate_returns_motions_in_data_units(checkpoint):
    generator = flowmotion.Generator.load(checkpoint)
    assert generator.fps == 20.0 and generator.skeleton == "humanml3d"
    motions = generator.generate(CAPTIONS[:2], seconds=1.0, seed=4, steps=3, n=2)
    assert [(m.prompt, m.seed) for m in motions] == [(CAPTIONS[0], 4), (CAPTIONS[0], 5), (CAPTIONS[1], 6),
                                                     (CAPTIONS[1], 7)]
    assert all(m.features.shape == (20, 263) and m.features.dtype == np.float32 for m in motions)
    again = generator.generate(CAPTIONS[:2], seconds=1.0, seed=4, steps=3, n=2)
    assert all(np.array_equal(a.features, b.features) for a, b in zip(motions, again))
    assert not np.array_equal(motions[0].features, motions[1].features)


def test_motions_recover_joints_and_save_by_extension(checkpoint, tmp_path):
    (motion,) = flowmotion.Generator.load(checkpoint).generate("a person walks", seconds=1.0, steps=2)
    assert motion.joints.shape == (20, 22, 3)
    assert motion.rotations.shape == (20, 22, 4)
    # The features round-trip through the file; the joints are the recovery of those features.
    motion.save(tmp_path / "walk.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "walk.npy"), motion.features)
    np.testing.assert_allclose(flowmotion.features.recover_joints(np.load(tmp_path / "walk.npy")), motion.joints)
    motion.save(tmp_path / "walk.bvh")
    assert flowmotion.io.read_bvh(tmp_path / "walk.bvh") is not None
    motion.save(tmp_path / "walk.exr")
    assert flowmotion.io.read_exr(tmp_path / "walk.exr").attributes["prompt"] == "a person walks"
    motion.save(tmp_path / "results.npy")
    results = np.load(tmp_path / "results.npy", allow_pickle=True).item()
    assert results["text"] == ["a person walks"] and list(results["lengths"]) == [20]
    with pytest.raises(ValueError, match="cannot save"):
        motion.save(tmp_path / "walk.fbx")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(prompts=""), "empty"),
        (dict(prompts="   "), "empty"),
        (dict(seconds=0.4), "between 0.5 and 9.8"),
        (dict(seconds=10.0), "between 0.5 and 9.8"),
        (dict(steps=0), "steps"),
        (dict(guidance=-1.0), "guidance"),
        (dict(solver="rk45"), "solver"),
        (dict(time_exponent=0.0), "time_exponent"),
        (dict(time_exponent=float("nan")), "time_exponent"),
    ],
)
def test_bad_generation_inputs_raise_value_error(checkpoint, kwargs, message):
    generator = flowmotion.Generator.load(checkpoint)
    arguments = dict(prompts="a person walks", seconds=1.0, steps=2) | kwargs
    with pytest.raises(ValueError, match=message):
        generator.generate(**arguments)


def test_the_time_exponent_shapes_the_solvers_grid(checkpoint, tmp_path, capsys):
    generator = flowmotion.Generator.load(checkpoint)

    def motion(**kwargs):
        return generator.generate("a person walks", seconds=1.0, seed=1, **kwargs)[0].features

    # One step spans the whole path whatever the grid; with more, None is the default exponent.
    assert np.array_equal(motion(steps=1, time_exponent=1.0), motion(steps=1, time_exponent=3.0))
    default = motion(steps=3)
    assert np.array_equal(default, motion(steps=3, time_exponent=DEFAULT_TIME_EXPONENT))
    uniform = motion(steps=3, time_exponent=1.0)
    assert not np.array_equal(default, uniform)
    out = tmp_path / "uniform.npy"
    assert cli.main(["generate", "a person walks", "--model", str(checkpoint), "--seconds", "1", "--seed", "1",
                     "--steps", "3", "--time-exponent", "1", "--out", str(out), "--json"]) == cli.EXIT_OK
    capsys.readouterr()
    assert np.allclose(np.load(out), uniform)


def test_long_and_unknown_prompts_warn(checkpoint):
    generator = flowmotion.Generator.load(checkpoint)
    with pytest.warns(flowmotion.PromptWarning, match="truncated"):
        generator.generate("a person walks forward and then jumps high and waves", seconds=1.0, steps=1,
                           compose=False)
    with pytest.warns(flowmotion.PromptWarning, match="'zebra' unknown"):
        generator.generate("a zebra walks", seconds=1.0, steps=1)


def test_corrupt_checkpoint_is_a_format_error(tmp_path):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(flowmotion.FormatError, match="bad.pt"):
        flowmotion.Generator.load(bad)
    with pytest.raises(OSError):
        flowmotion.Generator.load(tmp_path / "absent.pt")


FUZZ_FINDINGS = os.path.join(os.path.dirname(__file__), "..", "..", "native", "tests", "fuzz", "regressions",
                             "checkpoint")


@pytest.mark.parametrize("name, why", [
    ("quantized-tensor-in-weights.pt", "is a quantized tensor"),
    ("tensor-as-dictionary-key.pt", "has a key that is not a string"),
    ("tensor-larger-than-its-record.pt", "is a tensor of shape [263] reaching 1052 bytes into a record of"),
    ("zip-directory-past-the-end.pt", "unreadable archive"),
])
def test_the_checkpoint_fuzzers_findings_are_refused_saying_why(name, why):
    # Damaged evaluator checkpoints that once crashed a reader or tripped LibTorch's own checks.
    path = os.path.join(FUZZ_FINDINGS, name)
    for reader in (flowmotion.Generator.load, flowmotion.Evaluator.load):
        with pytest.raises(flowmotion.FormatError, match=re.escape(why)):
            reader(path)


def test_two_threads_generating_in_bfloat16_at_once_get_what_one_gets(checkpoint):
    # The first bfloat16 generation makes the network's bfloat16 copy: two at once must not both make it.
    generator = flowmotion.Generator.load(checkpoint)
    request = dict(seconds=1.0, seed=3, steps=2, precision="bfloat16")
    results = [None, None]

    def run(i):
        results[i] = generator.generate(CAPTIONS[0], **request)[0].features

    threads = [threading.Thread(target=run, args=(i,)) for i in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    alone = generator.generate(CAPTIONS[0], **request)[0].features
    assert all(np.array_equal(result, alone) for result in results)


def test_cancel_from_another_thread_stops_generation(checkpoint):
    generator = flowmotion.Generator.load(checkpoint)
    token = flowmotion.CancelToken()
    started = threading.Event()
    outcome = {}

    def run():
        try:
            generator.generate("a person walks", seconds=9.0, steps=100000, progress=lambda done, total: started.set(),
                               cancel=token)
        except Exception as error:  # noqa: BLE001 (the test inspects it)
            outcome["error"] = error

    worker = threading.Thread(target=run)
    worker.start()
    assert started.wait(60)
    token.cancel()
    worker.join(60)
    assert not worker.is_alive()
    assert isinstance(outcome.get("error"), RuntimeError)


def test_text_embeddings_are_the_encoders_unit_vectors(checkpoint):
    generator = flowmotion.Generator.load(checkpoint)
    embeddings = generator.text_embeddings(["a person walks", "a person walks", "a person jumps twice"])
    assert embeddings.dtype == np.float32 and embeddings.shape[0] == 3
    np.testing.assert_allclose(np.linalg.norm(embeddings, axis=1), 1.0, atol=1e-5)
    np.testing.assert_array_equal(embeddings[0], embeddings[1])
    assert embeddings[0] @ embeddings[2] < 0.999
    # Alone or batched with longer prompts, up to the padding's rounding.
    np.testing.assert_allclose(generator.text_embeddings("a person walks")[0], embeddings[0], atol=1e-5)
    with pytest.raises(ValueError, match="prompt 1 is empty"):
        generator.text_embeddings(["a person walks", " "])
    with pytest.raises(TypeError, match="must be a str"):
        generator.text_embeddings([3])


def test_train_rejects_bad_options(tmp_path):
    data = write_dataset(tmp_path / "data")
    with pytest.raises(ValueError, match="preset"):
        flowmotion.train(data, tmp_path / "m.pt", preset="huge")
    with pytest.raises(ValueError, match="steps"):
        flowmotion.train(data, tmp_path / "m.pt", steps=0)
    with pytest.raises(TypeError, match="colour"):
        flowmotion.train(data, tmp_path / "m.pt", colour=3)
    with pytest.raises(FileNotFoundError):
        flowmotion.train(tmp_path / "absent", tmp_path / "m.pt")
    with pytest.raises(ValueError, match="precision"):
        flowmotion.train(data, tmp_path / "m.pt", precision="float16")
    with pytest.raises(FileNotFoundError, match="text encoder"):
        flowmotion.train(data, tmp_path / "m.pt", text_encoder_from=tmp_path / "absent.pt")
    with pytest.raises(ValueError, match="decay_steps must be between 0 and steps"):
        flowmotion.train(data, tmp_path / "m.pt", steps=3, decay_steps=4)
    with pytest.raises(FileNotFoundError, match="start from"):
        flowmotion.train(data, tmp_path / "m.pt", init_from=tmp_path / "absent.pt")
    with pytest.raises(TypeError, match="word_tokens must be a bool"):
        flowmotion.train(data, tmp_path / "m.pt", word_tokens=1)


def test_cli_warm_start_adds_word_tokens_to_a_trained_model(checkpoint, tmp_path, capsys):
    data = write_dataset(tmp_path / "data")
    out = tmp_path / "words.pt"
    args = ["train", str(data), "--out", str(out), "--steps", "2", "--batch-size", "4", "--threads", "1",
            "--init-from", str(checkpoint), "--word-tokens", "--json"]
    assert cli.main(args) == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out)["step"] == 2
    plain, worded = flowmotion.Generator.load(checkpoint), flowmotion.Generator.load(out)
    # The word projection: text width 16 -> network width 16, weights and biases.
    assert worded.parameters == plain.parameters + 16 * 16 + 16
    motion = worded.generate("a person walks forward", seconds=1.0, steps=2)[0]
    assert np.isfinite(motion.features).all()
    assert cli.main(args + ["--resume", str(out)]) == cli.EXIT_BAD_INPUT
    assert "give one of them" in capsys.readouterr().err


def test_a_guidance_distillation_starts_as_its_teachers_conditional_pass(checkpoint, tmp_path):
    data, sized, out = write_dataset(tmp_path / "data"), tmp_path / "sized.pt", tmp_path / "one-pass.pt"
    flowmotion.fit_lengths(checkpoint, data, out=sized)
    flowmotion.train(data, out, steps=1, batch_size=4, guidance_teacher=sized, learning_rate=1e-12, threads=1)
    teacher, student = flowmotion.Generator.load(sized), flowmotion.Generator.load(out)
    assert student.guides_in_one_pass and not teacher.guides_in_one_pass
    # The same text encoder: the teacher's durations from the words hold.
    np.testing.assert_array_equal(student.estimate_seconds(CAPTIONS), teacher.estimate_seconds(CAPTIONS))
    assert student.parameters == teacher.parameters + 2 * (16 * 16 + 16)  # the guidance embedding's two layers
    request = dict(seconds=1.0, seed=2, steps=3)
    (conditional,) = teacher.generate(CAPTIONS[0], guidance=1.0, **request)
    (guided,) = teacher.generate(CAPTIONS[0], guidance=3.0, **request)
    (one_pass,) = student.generate(CAPTIONS[0], guidance=3.0, **request)
    # The guidance input starts at zero: whatever the scale, the teacher's pass with the caption.
    np.testing.assert_allclose(one_pass.features, conditional.features, rtol=0, atol=1e-5)
    assert np.abs(guided.features - conditional.features).max() > 1e-2
    with pytest.warns(flowmotion.PromptWarning, match="guidance 7 is outside the 1-5 this checkpoint was distilled on"):
        student.generate(CAPTIONS[0], guidance=7.0, **request)


def test_cli_train_distils_guidance_into_one_pass(checkpoint, tmp_path, capsys):
    out = tmp_path / "one-pass.pt"
    args = ["train", str(write_dataset(tmp_path / "data")), "--out", str(out), "--steps", "2", "--batch-size", "4",
            "--threads", "1", "--guidance-teacher", str(checkpoint), "--json"]
    assert cli.main(args) == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out)["step"] == 2
    assert flowmotion.Generator.load(out).guides_in_one_pass


def test_guidance_distillation_refuses_what_it_cannot_do(checkpoint, tmp_path):
    data = write_dataset(tmp_path / "data")
    with pytest.raises(FileNotFoundError, match="guidance teacher"):
        flowmotion.train(data, tmp_path / "m.pt", guidance_teacher=tmp_path / "absent.pt")
    with pytest.raises(ValueError, match="do not give init_from, text_encoder_from or word_tokens"):
        flowmotion.train(data, tmp_path / "m.pt", guidance_teacher=checkpoint, init_from=checkpoint)
    one_pass = tmp_path / "one-pass.pt"
    flowmotion.train(data, one_pass, steps=1, batch_size=4, guidance_teacher=checkpoint, threads=1)
    with pytest.raises(ValueError, match="already guides in one pass"):
        flowmotion.train(data, tmp_path / "m.pt", steps=2, batch_size=4, guidance_teacher=one_pass, threads=1)
    with pytest.raises(ValueError, match="is a distillation: resume it with its guidance_teacher or reflow_teacher"):
        flowmotion.train(data, one_pass, steps=2, batch_size=4, resume=one_pass, threads=1)
    with pytest.raises(ValueError, match="is not a distillation"):
        flowmotion.train(data, checkpoint, steps=4, batch_size=4, resume=checkpoint, guidance_teacher=checkpoint,
                         threads=1)
    # With its teacher the distillation resumes.
    assert flowmotion.train(data, one_pass, steps=2, batch_size=4, resume=one_pass, guidance_teacher=checkpoint,
                            threads=1)["step"] == 2


def test_cli_train_reflows_a_one_pass_model_and_refuses_a_two_pass_teacher(checkpoint, tmp_path, capsys):
    data = write_dataset(tmp_path / "data")
    one_pass, reflowed = tmp_path / "one-pass.pt", tmp_path / "reflowed.pt"
    flowmotion.train(data, one_pass, steps=1, batch_size=4, guidance_teacher=checkpoint, threads=1)
    args = ["train", str(data), "--out", str(reflowed), "--steps", "2", "--batch-size", "4", "--threads", "1",
            "--reflow-teacher", str(one_pass), "--reflow-teacher-steps", "3", "--json"]
    assert cli.main(args) == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out)["step"] == 2
    assert flowmotion.Generator.load(reflowed).guides_in_one_pass
    assert flowmotion.train(data, reflowed, steps=3, batch_size=4, resume=reflowed, reflow_teacher=one_pass,
                            reflow_teacher_steps=3, threads=1)["step"] == 3
    with pytest.raises(ValueError, match="guides in two passes: distil its guidance first"):
        flowmotion.train(data, tmp_path / "m.pt", steps=1, batch_size=4, reflow_teacher=checkpoint, threads=1)
    with pytest.raises(ValueError, match="give guidance_teacher or reflow_teacher"):
        flowmotion.train(data, tmp_path / "m.pt", guidance_teacher=checkpoint, reflow_teacher=one_pass)
    with pytest.raises(ValueError, match="reflow_teacher_steps must be at least 1"):
        flowmotion.train(data, tmp_path / "m.pt", reflow_teacher=one_pass, reflow_teacher_steps=0)
    with pytest.raises(FileNotFoundError, match="reflow teacher"):
        flowmotion.train(data, tmp_path / "m.pt", reflow_teacher=tmp_path / "absent.pt")


def test_cli_train_passes_the_decay_to_the_core(tmp_path, capsys):
    data = write_dataset(tmp_path / "data")
    args = ["train", str(data), "--out", str(tmp_path / "m.pt"), "--steps", "3", "--decay-steps", "4"]
    assert cli.main(args) == cli.EXIT_BAD_INPUT
    assert "decay_steps must be between 0 and steps (3), got 4" in capsys.readouterr().err


def test_cli_generate_writes_the_motion(checkpoint, tmp_path, capsys):
    out = tmp_path / "walk.npy"
    code = cli.main(["generate", "a person walks forward", "--model", str(checkpoint), "--seconds", "1.5",
                     "--steps", "2", "--seed", "3", "--out", str(out), "--json"])
    assert code == cli.EXIT_OK
    written = json.loads(capsys.readouterr().out)
    assert written == [{"path": str(out), "prompt": "a person walks forward", "seed": 3, "frames": 30, "fps": 20.0,
                        "clauses": ["a person walks forward"]}]
    assert np.load(out).shape == (30, 263)
    code = cli.main(["generate", "a person walks", "--model", str(checkpoint), "--seconds", "20", "--out", str(out)])
    assert code == cli.EXIT_BAD_INPUT
    assert "between 0.5 and 9.8" in capsys.readouterr().err


def test_prompts_of_several_actions_are_composed_clause_by_clause(checkpoint, tmp_path, capsys):
    generator = flowmotion.Generator.load(checkpoint)
    prompt = "a person walks, then jumps"
    composed = generator.generate(prompt, seconds=3.0, seed=2, steps=2)[0]
    whole = generator.generate(prompt, seconds=3.0, seed=2, steps=2, compose=False)[0]
    assert composed.clauses == ("a person walks", "a person jumps") and whole.clauses == (prompt,)
    assert composed.features.shape == whole.features.shape == (60, 263)
    assert not np.array_equal(composed.features, whole.features)
    # One action: the same motion either way.
    one = [generator.generate("a person walks", seconds=2.0, seed=2, steps=2, compose=c)[0] for c in (True, False)]
    np.testing.assert_array_equal(one[0].features, one[1].features)
    with pytest.warns(flowmotion.PromptWarning, match="generated as one"):
        short = generator.generate(prompt, seconds=1.5, steps=1)[0]
    assert short.clauses == (prompt,)
    with pytest.raises(TypeError, match="compose"):
        generator.generate(prompt, compose="yes")
    out = tmp_path / "two.npy"
    for flags, clauses in (([], ["a person walks", "a person jumps"]), (["--no-compose"], [prompt])):
        assert cli.main(["generate", prompt, "--model", str(checkpoint), "--seconds", "3", "--steps", "1",
                         "--out", str(out), "--json", *flags]) == cli.EXIT_OK
        assert json.loads(capsys.readouterr().out)[0]["clauses"] == clauses


def test_bfloat16_generation_is_an_option(checkpoint):
    generator = flowmotion.Generator.load(checkpoint)
    half = generator.generate("a person walks", seconds=1.0, seed=3, steps=4, precision="bfloat16")[0]
    full = generator.generate("a person walks", seconds=1.0, seed=3, steps=4)[0]
    assert half.features.shape == full.features.shape and np.isfinite(half.features).all()
    with pytest.raises(ValueError, match="precision"):
        generator.generate("a person walks", seconds=1.0, precision="float16")


def test_export_drops_the_trainer_state_and_generates_the_same(checkpoint, tmp_path, capsys):
    exported = tmp_path / "exported.pt"
    assert cli.main(["export", str(checkpoint), "--out", str(exported)]) == 0
    assert "wrote" in capsys.readouterr().out
    # AdamW keeps two moments per weight: without them the file is well under half the size.
    assert os.path.getsize(exported) < 0.5 * os.path.getsize(checkpoint)
    source, copy = flowmotion.Generator.load(checkpoint), flowmotion.Generator.load(exported)
    assert copy.parameters == source.parameters > 0
    assert copy.objective == source.objective
    a = source.generate("a person walks", seconds=1.0, seed=3, steps=4)[0].features
    b = copy.generate("a person walks", seconds=1.0, seed=3, steps=4)[0].features
    np.testing.assert_array_equal(a, b)
    with pytest.raises(FileNotFoundError):
        flowmotion.export_checkpoint(tmp_path / "absent.pt", tmp_path / "x.pt")


def test_fit_lengths_gives_prompts_their_durations_and_composed_clauses_their_shares(checkpoint, tmp_path, capsys):
    data = tmp_path / "lengths"
    (data / "new_joint_vecs").mkdir(parents=True)
    (data / "texts").mkdir()
    np.save(data / "Mean.npy", np.zeros(263, np.float32))
    np.save(data / "Std.npy", np.ones(263, np.float32))
    lengths = [40, 48, 60, 80]
    for clip, (caption, frames) in enumerate(zip(CAPTIONS, lengths)):
        np.save(data / "new_joint_vecs" / f"c{clip}.npy", np.zeros((frames, 263), np.float32))
        (data / "texts" / f"c{clip}.txt").write_text(f"{caption}#a/DET person/NOUN#0.0#0.0\n")
    (data / "train.txt").write_text("".join(f"c{clip}\n" for clip in range(4)))
    (data / "val.txt").write_text("c1\nc3\n")

    plain = flowmotion.Generator.load(checkpoint)
    assert not plain.has_length_estimator
    with pytest.raises(ValueError, match="fit-lengths"):
        plain.estimate_seconds(CAPTIONS[0])
    assert plain.generate(CAPTIONS[0], steps=1)[0].seconds == 6.0  # the fallback without one

    fitted = tmp_path / "fitted.pt"
    # The tiny model's text encoder is its own: fitted to its four captions (8 dimensions), near exact.
    assert cli.main(["fit-lengths", str(checkpoint), "--data", str(data), "--out", str(fitted), "--ridge", "1e-6",
                     "--json"]) == cli.EXIT_OK
    scores = json.loads(capsys.readouterr().out)
    assert scores["train"]["captions"] == 4 and scores["train"]["r_squared"] > 0.99
    assert scores["validation"]["captions"] == 2 and scores["validation"]["median_error_frames"] < 1.0
    generator = flowmotion.Generator.load(fitted)
    assert generator.has_length_estimator
    np.testing.assert_allclose(generator.estimate_seconds(CAPTIONS), np.array(lengths) / 20.0)
    two = f"{CAPTIONS[0]}, then {CAPTIONS[3]}"
    assert generator.estimate_seconds(two)[0] == pytest.approx(6.0)

    # Without seconds, each prompt gets its own duration, all in one batch (shorter ones padded);
    # seeds stay seed + p * n + m.
    steps_reported = []
    motions = generator.generate([CAPTIONS[0], CAPTIONS[1], two], seed=7, n=2, steps=2,
                                 progress=lambda done, total: steps_reported.append((done, total)))
    assert [m.seconds for m in motions] == [2.0, 2.0, 2.4, 2.4, 6.0, 6.0]
    assert [m.seed for m in motions] == [7, 8, 9, 10, 11, 12]
    assert steps_reported == [(1, 2), (2, 2)]
    alone = generator.generate(CAPTIONS[1], seed=9, steps=2)[0]
    np.testing.assert_allclose(alone.features, motions[2].features, atol=1e-5)  # batched apart from the others
    # The composed prompt's clauses in proportion to their estimates, 40 and 80 frames.
    assert motions[4].clause_frames == ((0, 40), (40, 120))
    assert generator.generate(two, seconds=3.0, steps=1)[0].clause_frames == ((0, 20), (20, 60))
    assert plain.generate(two, seconds=3.0, steps=1)[0].clause_frames == ((0, 30), (30, 60))
    # A set duration still rules.
    assert generator.generate(CAPTIONS[0], seconds=1.5, steps=1)[0].seconds == 1.5

    # In place by default; errors named.
    copy = tmp_path / "copy.pt"
    flowmotion.export_checkpoint(checkpoint, copy)
    flowmotion.fit_lengths(copy, data)
    assert flowmotion.Generator.load(copy).has_length_estimator
    with pytest.raises(FileNotFoundError, match="dataset"):
        flowmotion.fit_lengths(copy, tmp_path / "absent")
    with pytest.raises(ValueError, match="ridge"):
        flowmotion.fit_lengths(copy, data, ridge=-1.0)
    assert cli.main(["fit-lengths", str(tmp_path / "absent.pt"), "--data", str(data)]) != cli.EXIT_OK


def test_split_into_clauses_is_how_generate_composes():
    assert flowmotion.split_into_clauses("a person walks forward, then jumps twice") == [
        "a person walks forward", "a person jumps twice"]
    assert flowmotion.split_into_clauses("a person squats and stands back up") == ["a person squats and stands back up"]
    with pytest.raises(TypeError):
        flowmotion.split_into_clauses(["a person walks"])
    with pytest.raises(ValueError, match="empty"):
        flowmotion.split_into_clauses("  ")


def test_split_simultaneous_is_how_generate_reads_actions_at_once():
    assert flowmotion.split_simultaneous("a person walks forward while waving") == (
        "a person walks forward", "a person waving", ["arms"])
    assert flowmotion.split_simultaneous("a person walks forward and waves") is None
    with pytest.raises(TypeError, match="clause must be a str"):
        flowmotion.split_simultaneous(["a person walks"])
