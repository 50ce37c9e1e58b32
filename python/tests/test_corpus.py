"""The procedural corpus through the Python API and the CLI."""

import json
import os

import numpy as np
import pytest

from flowmotion import cli, corpus


def _files(root):
    out = {}
    for folder, _, names in os.walk(root):
        for name in names:
            path = os.path.join(folder, name)
            with open(path, "rb") as f:
                out[os.path.relpath(path, root)] = f.read()
    return out


def test_synthesize_writes_the_humanml3d_layout(tmp_path):
    summary = corpus.synthesize(tmp_path / "c", clips=8, seed=3, threads=2)
    assert summary["clips"] == 8
    assert summary["train"] + summary["val"] + summary["test"] == 8
    root = tmp_path / "c"
    ids = []
    for split in ("train", "val", "test"):
        ids += (root / f"{split}.txt").read_text().split()
    assert sorted(ids) == [f"{i:06d}" for i in range(8)]
    for clip_id in ids:
        joints = np.load(root / "new_joints" / f"{clip_id}.npy")
        features = np.load(root / "new_joint_vecs" / f"{clip_id}.npy")
        assert joints.shape[1:] == (22, 3) and 40 <= joints.shape[0] <= 196
        assert features.shape == (joints.shape[0] - 1, 263)
        lines = (root / "texts" / f"{clip_id}.txt").read_text().splitlines()
        assert 3 <= len(lines) <= 5
        assert all(line.count("#") == 3 and line.endswith("#0.0#0.0") for line in lines)
        labels = json.loads((root / "labels" / f"{clip_id}.json").read_text())
        assert labels["id"] == clip_id and labels["frames"] == joints.shape[0]
        assert all(a["family"] in corpus.families() for a in labels["actions"])
    assert np.load(root / "Mean.npy").shape == (263,)
    assert np.load(root / "Std.npy").shape == (263,)


def test_same_seed_same_files_other_seed_other_files(tmp_path):
    corpus.synthesize(tmp_path / "a", clips=5, seed=11, threads=1)
    corpus.synthesize(tmp_path / "b", clips=5, seed=11, threads=2)
    corpus.synthesize(tmp_path / "c", clips=5, seed=12, threads=2)
    a, b, c = (_files(tmp_path / name) for name in "abc")
    assert a == b
    assert a.keys() == c.keys()
    assert sum(a[k] != c[k] for k in a) > 5 * 3


def test_clip_matches_the_written_corpus(tmp_path):
    corpus.synthesize(tmp_path / "c", clips=3, seed=21, threads=2)
    one = corpus.clip(21, 2)
    np.testing.assert_array_equal(one["joints"], np.load(tmp_path / "c" / "new_joints" / "000002.npy"))
    assert one["labels"]["id"] == "000002"
    assert "\n".join(one["captions"]) + "\n" == (tmp_path / "c" / "texts" / "000002.txt").read_text()


def test_corpus_stats_reports_the_plausibility_figures(tmp_path):
    corpus.synthesize(tmp_path / "c", clips=20, seed=5)
    report = corpus.corpus_stats(tmp_path / "c")
    assert report["clips"] == 20 and report["clips_with_nan"] == 0
    assert report["jitter"] > 0
    assert corpus.plausibility_failures(report, reference=report) == []


def test_plausibility_failures_name_each_bar_missed():
    good = {"clips_with_nan": 0, "max_floor_penetration": 0.0, "slide_mean": 0.0, "jitter": 10.0}
    assert corpus.plausibility_failures(good) == []
    high = corpus.JITTER_RATIO_RANGE[1]
    bad = {"clips_with_nan": 2, "max_floor_penetration": corpus.MAX_FLOOR_PENETRATION * 1.5,
           "slide_mean": corpus.MAX_SLIDE_MEAN, "jitter": 10.0 * high * 1.1}
    failures = corpus.plausibility_failures(bad, reference=good)
    assert len(failures) == 4
    assert "NaN" in failures[0] and "floor" in failures[1] and "slide" in failures[2] and "jitter" in failures[3]
    assert corpus.plausibility_failures({**good, "jitter": 10.0 * high}, reference=good) == []


def test_bad_arguments_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="clips"):
        corpus.synthesize(tmp_path, clips=0)
    with pytest.raises(ValueError, match="threads"):
        corpus.synthesize(tmp_path, clips=2, threads=0)
    with pytest.raises(TypeError, match="seed"):
        corpus.synthesize(tmp_path, clips=2, seed=1.5)
    with pytest.raises(OSError, match="new_joints"):
        corpus.corpus_stats(tmp_path / "missing")


def test_cli_synth_and_corpus_stats(tmp_path, capsys):
    out = tmp_path / "cli"
    assert cli.main(["synth", "--clips", "6", "--seed", "4", "--out", str(out)]) == cli.EXIT_OK
    assert "wrote 6 clips" in capsys.readouterr().out
    assert cli.main(["corpus-stats", str(out)]) == cli.EXIT_OK
    report = capsys.readouterr().out
    assert "jitter" in report and "result: pass" in report
    assert cli.main(["corpus-stats", str(out), "--reference", str(out)]) == cli.EXIT_OK
    assert "jitter / reference" in capsys.readouterr().out
    assert cli.main(["synth", "--clips", "0", "--out", str(out)]) == cli.EXIT_BAD_INPUT
    assert cli.main(["corpus-stats", str(tmp_path / "nothing")]) == cli.EXIT_FAILURE


CMU = "/usr/share/assimp/models/BVH/01_03.bvh"
needs_cmu = pytest.mark.skipif(not os.path.exists(CMU), reason=f"{CMU} not found (assimp-testmodels)")


@needs_cmu
def test_import_bvh_detects_cmu_and_resamples_to_20_fps():
    joints, mapping = corpus.import_bvh(CMU)
    assert mapping == "cmu"
    with open(CMU) as f:
        frames_120 = int(next(line.split()[1] for line in f if line.startswith("Frames:")))
    assert joints.shape == ((frames_120 - 1) // 6 + 1, 22, 3)
    assert abs(joints[..., 1].min()) < 1e-6
    with pytest.raises(OSError, match="mapping"):
        corpus.import_bvh(CMU, mapping="no-such-preset-or-file")


@needs_cmu
def test_cli_import_bvh_with_segments(tmp_path):
    segments = tmp_path / "segments.txt"
    segments.write_text("0.0 2.5 a person walks forward\n2.0 4.0 a man keeps walking.\n")
    out = tmp_path / "real"
    assert cli.main(["import-bvh", CMU, "--out", str(out), "--segments", str(segments)]) == cli.EXIT_OK
    first = np.load(out / "new_joints" / "01_03_00.npy")
    assert first.shape == (51, 22, 3)
    assert np.load(out / "new_joint_vecs" / "01_03_01.npy").shape == (40, 263)
    assert (out / "texts" / "01_03_01.txt").read_text() == \
        "a man keeps walking.#a/X man/X keeps/X walking/X#0.0#0.0\n"
    assert (out / "all.txt").read_text().split() == ["01_03_00", "01_03_01"]
    bad = tmp_path / "bad.txt"
    bad.write_text("3 1 backwards\n")
    assert cli.main(["import-bvh", CMU, "--out", str(out), "--segments", str(bad)]) == cli.EXIT_BAD_INPUT
