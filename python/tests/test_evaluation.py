"""train_evaluator, the evaluation protocol and the train-evaluator / eval / sweep commands, end to end
on a small synthesized corpus with a tiny generator trained for a few steps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import flowmotion
from flowmotion import cli, evaluation
from flowmotion._native_loader import load_native

TINY_GENERATOR = dict(width=16, layers=1, heads=2, feedforward=32, text_width=16, text_layers=1, text_heads=2,
                      text_feedforward=32, text_embedding=8, text_max_tokens=8, text_steps=2, text_batch_size=4,
                      threads=1)
TINY_EVALUATOR = dict(word_embedding=8, text_hidden=16, movement_width=16, motion_hidden=16, embedding=16,
                      max_words=12, threads=1)
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """A synthesized corpus whose clips are cut to a multiple of 4 frames, so that every draw of an
    item gives the same window (the loader rounds lengths down to 4 and picks a random offset)."""
    root = tmp_path_factory.mktemp("evaluation") / "corpus"
    summary = flowmotion.corpus.synthesize(root, clips=240, seed=5, threads=2)
    assert summary["test"] >= 32
    for path in (root / "new_joint_vecs").glob("*.npy"):
        clip = np.load(path)
        np.save(path, clip[:min(len(clip), 196) // 4 * 4])
    return root


@pytest.fixture(scope="module")
def models(corpus, tmp_path_factory):
    root = tmp_path_factory.mktemp("models")
    seen = []
    result = flowmotion.train_evaluator(corpus, root / "eval.pt", steps=4, batch_size=16, progress=seen.append,
                                        **TINY_EVALUATOR)
    assert result["step"] == 4 and not result["cancelled"]
    assert [p["step"] for p in seen] == [1, 2, 3, 4] and seen[0]["phase"] == "evaluator"
    flowmotion.train(corpus, root / "gen.pt", steps=2, batch_size=4, **TINY_GENERATOR)
    flowmotion.train(corpus, root / "diffusion.pt", steps=2, batch_size=4, objective="diffusion", **TINY_GENERATOR)
    return root / "eval.pt", root / "gen.pt", root / "diffusion.pt"


def test_train_evaluator_validates_and_reloads(models, corpus):
    evaluator = flowmotion.Evaluator.load(models[0])
    assert evaluator.features == 263
    assert evaluator.config["embedding"] == 16
    texts = evaluator.embed_texts([["a", "person", "walk"]], [["DET", "NOUN", "VERB"]])
    motions = evaluator.embed_motions([np.load(next((corpus / "new_joint_vecs").glob("*.npy")))])
    assert texts.shape == motions.shape == (1, 16)
    np.testing.assert_allclose(np.linalg.norm(motions, axis=1), 1.0, rtol=1e-5)
    with pytest.raises(TypeError, match="unexpected keyword"):
        flowmotion.train_evaluator(corpus, models[0].parent / "x.pt", hidden=3)
    with pytest.raises(FileNotFoundError, match="data directory"):
        flowmotion.train_evaluator(corpus / "absent", models[0].parent / "x.pt")


def test_eval_writes_the_table_and_the_real_row_is_its_own_reference(models, corpus, tmp_path, capsys):
    evaluator, generator, _ = models
    out = tmp_path / "eval"
    code = cli.main(["eval", "--evaluator", str(evaluator), "--data", str(corpus), "--quick", "--replications", "2",
                     "--samples", "1000", "--steps", "2", "--out", str(out), str(generator)])
    assert code == cli.EXIT_OK
    printed = capsys.readouterr()
    assert "QUICK" in printed.out and "ETA" in printed.err
    result = json.loads((out / "table.json").read_text())
    assert result["rows"][1]["solver"] == "euler"
    assert result["mode"] == "QUICK" and result["quick"]
    real, model = result["rows"]
    assert real["label"] == evaluation.REAL_ROW and model["checkpoint"] == str(generator)
    # Every test item is drawn with the same window as in the reference set: identical sets.
    assert result["texts_per_replication"] == result["split_items"]
    assert abs(real["metrics"]["fid"]["mean"]) < 1e-4
    assert model["metrics"]["fid"]["mean"] > 1e-3
    for row in (real, model):
        assert len(row["metrics"]["r_precision_top1"]["values"]) == 2
        top = [row["metrics"][f"r_precision_top{k}"]["mean"] for k in (1, 2, 3)]
        assert 0 <= top[0] <= top[1] <= top[2] <= 1
        assert row["metrics"]["label_accuracy"] is not None
    assert model["multimodality"] > 0 and model["parameters"] > 0
    assert model["metrics"]["seconds_per_sample"]["mean"] > 0
    # The corpus's own motion does what its labels say far more often than a 2-step generator, alone
    # and in sequences.
    for key in ("label_accuracy", "label_accuracy_single", "label_accuracy_sequence"):
        assert real["metrics"][key]["mean"] > 0.8, key
    assert model["fid_j"] is None and any("FID-J" in note for note in result["notes"])  # two rows only
    markdown = (out / "table.md").read_text()
    assert markdown.startswith("# QUICK Evaluation") and "| Real motion |" in markdown
    assert "| Label acc. ↑ | 1 action ↑ | 2-3 actions ↑ |" in markdown
    assert result["protocol"]["compose"] and "(composition on)" in markdown
    assert result["protocol"]["time_exponent"] == 2.0 and "time grid (i / steps)^2" in markdown
    assert result["protocol"]["precision"] == "float32" and "network in float32." in markdown
    # The tiny generator has no length estimator: its composed prompts were cut into equal parts.
    assert model["length_estimator"] is False
    assert f"on equal parts for {model['label']}" in markdown
    model["length_estimator"] = True
    assert f"clauses sized by the checkpoint's length estimator for {model['label']};" in \
        evaluation.markdown_table(result)
    assert (out / "table_fid_jitter.png").read_bytes().startswith(PNG_MAGIC)


def test_eval_can_generate_every_prompt_whole_on_the_uniform_time_grid_in_bfloat16(models, corpus, tmp_path, capsys):
    evaluator, generator, _ = models
    out = tmp_path / "whole"
    code = cli.main(["eval", "--evaluator", str(evaluator), "--data", str(corpus), "--quick", "--replications", "1",
                     "--steps", "2", "--no-compose", "--time-exponent", "1", "--precision", "bfloat16", "--out",
                     str(out), str(generator)])
    assert code == cli.EXIT_OK
    capsys.readouterr()
    result = json.loads((out / "table.json").read_text())
    protocol = result["protocol"]
    assert not protocol["compose"] and protocol["time_exponent"] == 1.0 and protocol["precision"] == "bfloat16"
    markdown = (out / "table.md").read_text()
    assert "(composition off)" in markdown and "uniform time grid" in markdown and "network in bfloat16." in markdown
    with pytest.raises(ValueError, match="time_exponent"):
        evaluation.Protocol(time_exponent=0.0).validate()
    with pytest.raises(ValueError, match="precision must be float32 or bfloat16"):
        evaluation.Protocol(precision="float16").validate()


class _Labelled:
    """The one part of an evaluated split that label accuracy reads: labels by clip id."""

    def __init__(self, labels):
        self._labels = labels

    def labels(self, clip_id):
        return self._labels[clip_id]


def test_label_accuracy_is_split_between_single_actions_and_sequences():
    from test_evaluation_metrics import _walk

    def action(family, direction, start, end):
        return {"family": family, "direction": direction, "start_seconds": start, "end_seconds": end}

    split = _Labelled({
        "single": {"frames": 40, "fps": 20.0, "actions": [action("walk_forward", "forward", 0.0, 2.0)]},
        # The motion walks forward throughout: its first action passes, its second (backward) fails.
        "sequence": {"frames": 40, "fps": 20.0, "actions": [action("walk_forward", "forward", 0.0, 1.0),
                                                            action("walk_backward", "backward", 1.0, 2.0)]},
        "unlabelled": None})
    shares = evaluation.protocol._label_accuracy(split, ["single", "sequence", "unlabelled"], [_walk(40, 2.0)] * 3)
    assert shares == {"label_accuracy": pytest.approx(2 / 3), "label_accuracy_single": 1.0,
                      "label_accuracy_sequence": 0.5}
    assert evaluation.protocol._label_accuracy(split, ["unlabelled"], [_walk(40, 2.0)]) == {
        "label_accuracy": None, "label_accuracy_single": None, "label_accuracy_sequence": None}


def test_sweep_writes_tables_and_plots_with_fid_j(models, corpus, tmp_path):
    evaluator, generator, _ = models
    out = tmp_path / "sweep"
    # On the uniform grid the tiny generator's rows keep their Jitter close enough to one another that
    # FID-J's outlier rule leaves all five (measured; on the default grid it drops one).
    code = cli.main(["sweep", "--evaluator", str(evaluator), "--data", str(corpus), "--quick", "--replications", "2",
                     "--samples", "32", "--out", str(out), str(generator), "--steps", "2", "--steps-list", "1,2",
                     "--guidance-list", "0.5,2.5", "--time-exponent", "1"])
    assert code == cli.EXIT_OK
    steps = json.loads((out / "sweep_steps.json").read_text())
    assert [row["label"] for row in steps["rows"]] == [evaluation.REAL_ROW, "steps=1", "steps=2"]
    assert [row["steps"] for row in steps["rows"][1:]] == [1, 2]
    # Five rows give FID-J; the real row is the reference point itself.
    assert steps["rows"][0]["fid_j"] == pytest.approx(0.0, abs=1e-12)
    guidance = json.loads((out / "sweep_guidance.json").read_text())
    assert [row["label"] for row in guidance["rows"]] == [evaluation.REAL_ROW, "guidance=0.5", "guidance=2.5"]
    assert [row["guidance"] for row in guidance["rows"][1:]] == [0.5, 2.5]
    # 2 steps at guidance 2.5 is in both sweeps: evaluated once, so even its timing is the same in both.
    assert guidance["rows"][2]["metrics"] == steps["rows"][2]["metrics"]
    for name in ("sweep_steps.png", "sweep_guidance.png", "sweep_steps_fid_jitter.png"):
        assert (out / name).read_bytes().startswith(PNG_MAGIC)
    assert "QUICK" in (out / "sweep_guidance.md").read_text()


def test_a_diffusion_checkpoint_is_evaluated_with_its_own_sampler(models, corpus, tmp_path):
    evaluator, _, diffusion = models
    protocol = evaluation.with_overrides(evaluation.QUICK, replications=2, steps=3)
    result = evaluation.evaluate(evaluation.variants_for([str(diffusion)], protocol), evaluator, corpus,
                                 protocol=protocol)
    assert [row["solver"] for row in result["rows"]] == [None, "ddim"]
    assert result["rows"][1]["metrics"]["fid"]["mean"] > 0


def test_train_evaluator_command(corpus, tmp_path, capsys):
    out = tmp_path / "cli_eval.pt"
    assert cli.main(["train-evaluator", str(corpus), "--out", str(out), "--steps", "1", "--batch-size", "4",
                     "--threads", "1", "--json"]) == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out)["step"] == 1
    assert flowmotion.Evaluator.load(out).features == 263


def _eval_error(args, capsys):
    code = cli.main(["eval", "--quick", *args])
    return code, capsys.readouterr().err


def test_bad_inputs_give_clear_errors(models, corpus, tmp_path, capsys):
    evaluator, generator, _ = models
    common = ["--data", str(corpus), "--out", str(tmp_path / "x"), str(generator)]

    code, err = _eval_error(["--evaluator", str(tmp_path / "absent.pt"), *common], capsys)
    assert code == cli.EXIT_FAILURE and "evaluator checkpoint not found" in err

    code, err = _eval_error(["--evaluator", str(generator), *common], capsys)
    assert code == cli.EXIT_BAD_INPUT and "not a FlowMotion evaluator checkpoint" in err

    (corpus / "empty.txt").write_text("")
    code, err = _eval_error(["--evaluator", str(evaluator), "--split", "empty", *common], capsys)
    assert code == cli.EXIT_BAD_INPUT and "holds 0 usable items" in err

    kit = tmp_path / "kit"
    (kit / "new_joint_vecs").mkdir(parents=True)
    (kit / "texts").mkdir()
    np.save(kit / "Mean.npy", np.zeros(251, np.float32))
    np.save(kit / "Std.npy", np.ones(251, np.float32))
    for clip in range(4):
        np.save(kit / "new_joint_vecs" / f"k{clip}.npy", np.random.default_rng(clip).normal(size=(48, 251)))
        (kit / "texts" / f"k{clip}.txt").write_text("a person walks#a/DET person/NOUN walk/VERB#0.0#0.0\n")
    (kit / "train.txt").write_text("".join(f"k{clip}\n" for clip in range(4)))
    flowmotion.train_evaluator(kit, tmp_path / "kit_eval.pt", steps=1, batch_size=4, **TINY_EVALUATOR)
    code, err = _eval_error(["--evaluator", str(tmp_path / "kit_eval.pt"), *common], capsys)
    assert code == cli.EXIT_BAD_INPUT and "embeds motions of 251 features" in err

    assert cli.main(["sweep", "--evaluator", str(evaluator), "--data", str(corpus), str(generator)]) == \
        cli.EXIT_BAD_INPUT
    assert "--steps-list" in capsys.readouterr().err


def test_the_humanml3d_layout_as_distributed(reference_data, tmp_path):
    """HumanML3D's folders as its repository lays them out, from the real reference clip: its mirror as
    the M-prefixed clip (left and right joints swapped, x negated, features extracted again, as the
    dataset's own scripts make them), a caption of the whole clip and one of a sub-segment, and every
    split file the dataset ships."""
    root = tmp_path / "HumanML3D"
    for folder in ("new_joint_vecs", "new_joints", "texts"):
        (root / folder).mkdir(parents=True)
    for name in ("Mean.npy", "Std.npy", "new_joint_vecs/012314.npy", "new_joints/012314.npy"):
        (root / name).write_bytes((Path(reference_data) / name).read_bytes())
    names = flowmotion.skeletons.get("humanml3d").joint_names
    swapped = [names.index(n.replace("left", "#").replace("right", "left").replace("#", "right")) for n in names]
    mirrored = np.load(root / "new_joints" / "012314.npy")[:, swapped] * np.array([-1.0, 1.0, 1.0], np.float32)
    np.save(root / "new_joints" / "M012314.npy", mirrored)
    np.save(root / "new_joint_vecs" / "M012314.npy", flowmotion.features.extract(mirrored))
    lines = ("a person serves a tennis ball#a/DET person/NOUN serve/VERB a/DET tennis/NOUN ball/NOUN#0.0#0.0\n"
             "a person tosses the ball up#a/DET person/NOUN toss/VERB the/DET ball/NOUN up/ADP#1.0#4.0\n")
    for clip in ("012314", "M012314"):
        (root / "texts" / f"{clip}.txt").write_text(lines)
    for split in ("train", "train_val", "all"):
        (root / f"{split}.txt").write_text("012314\nM012314\n")
    for split in ("val", "test"):
        (root / f"{split}.txt").write_text("")

    dataset = load_native().evaluation.Dataset.load(str(root), "train")
    assert (dataset.name, dataset.fps, dataset.features, dataset.problems) == ("humanml3d", 20.0, 263, [])
    assert dataset.size == 4  # each clip whole (170 frames) and its segment 1.0 s .. 4.0 s (60 frames)
    items = dataset.gather(list(range(4)), 0)
    assert sorted((clip, len(text.split())) for clip, text in zip(items["ids"], items["texts"])) == [
        ("012314", 6), ("012314", 6), ("M012314", 6), ("M012314", 6)]
    assert sorted(items["lengths"]) == [60, 60, 168, 168]  # rounded down to multiples of 4
    # Each item is a window of its own clip's file (a whole clip's starts at frame 0, 1 or 2).
    for clip, window, length in zip(items["ids"], items["features"], items["lengths"]):
        stored = np.load(root / "new_joint_vecs" / f"{clip}.npy")
        starts = range(3) if length == 168 else range(20, 23)
        assert any(np.allclose(window, stored[s:s + length], atol=1e-5) for s in starts), (clip, length)
    # The mirror moves the other way across: its pelvis's sideways velocity (feature 1) is the original's
    # negated, up to the retargeting onto the dataset's body, which is not quite symmetric.
    original = flowmotion.features.extract(np.load(root / "new_joints" / "012314.npy"))[:, 1]
    assert np.corrcoef(np.load(root / "new_joint_vecs" / "M012314.npy")[:, 1], original)[0, 1] < -0.99
    assert load_native().evaluation.Dataset.load(str(root), "all").size == 4
