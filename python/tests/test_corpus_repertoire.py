"""The corpus's repertoires: the first stays the shipped model's, the later ones add families whose own
motion is plausible and passes its own label checks."""

import pytest

from flowmotion import cli, corpus
from flowmotion.evaluation import metrics

from test_corpus import _files

ADDED_FAMILIES = [f for f in corpus.families(corpus.LATEST_REPERTOIRE) if f not in corpus.families(1)]


def test_the_default_repertoire_is_the_first_and_later_ones_begin_with_it():
    assert corpus.DEFAULT_REPERTOIRE == 1
    assert corpus.families() == corpus.families(1)
    for repertoire in range(2, corpus.LATEST_REPERTOIRE + 1):
        earlier, later = corpus.families(repertoire - 1), corpus.families(repertoire)
        assert later[:len(earlier)] == earlier and len(later) > len(earlier)
    for bad in (0, corpus.LATEST_REPERTOIRE + 1):
        with pytest.raises(ValueError, match="repertoire"):
            corpus.families(bad)


def test_the_first_repertoire_writes_the_default_corpus_and_a_later_one_another(tmp_path):
    corpus.synthesize(tmp_path / "default", clips=6, seed=8)
    corpus.synthesize(tmp_path / "first", clips=6, seed=8, repertoire=1)
    corpus.synthesize(tmp_path / "later", clips=6, seed=8, repertoire=corpus.LATEST_REPERTOIRE)
    default, first, later = (_files(tmp_path / name) for name in ("default", "first", "later"))
    assert default == first
    assert default.keys() == later.keys() and default != later


def test_synth_cli_takes_a_repertoire_and_counts_its_families(tmp_path, capsys):
    assert cli.main(["synth", "--clips", "30", "--seed", "2", "--repertoire", "2", "--out", str(tmp_path / "c")]) == 0
    out = capsys.readouterr().out
    assert f"of {len(corpus.families(2))} families drawn" in out
    labelled = {a["family"] for clip_id in range(30)
                for a in corpus.clip(2, clip_id, repertoire=2)["labels"]["actions"]}
    assert labelled <= set(corpus.families(2))
    assert all(f"{name} " in out for name in labelled)


def test_family_clip_refuses_unknown_families():
    with pytest.raises(ValueError, match="unknown action family"):
        corpus.family_clip(["cartwheel"])


@pytest.mark.parametrize("family", ADDED_FAMILIES)
def test_an_added_family_is_plausible_and_passes_its_own_label_checks(family, tmp_path):
    clips = [corpus.family_clip([family], seed) for seed in range(4)]
    for clip in clips:
        assert [a["family"] for a in clip["labels"]["actions"]] == [family]
    result = metrics.label_accuracy([c["joints"] for c in clips], [c["labels"] for c in clips])
    assert result["total"] >= len(clips)  # every added family is checked on something
    failed = [check for check in result["checks"] if not check["passed"]]
    assert failed == []
    corpus.write_clips(tmp_path, [(f"{i:06d}", c["joints"], ["a caption"]) for i, c in enumerate(clips)])
    report = corpus.corpus_stats(tmp_path)
    assert corpus.plausibility_failures(report) == []
    assert report["frames_beyond_limits"] < 0.001


def test_the_later_repertoire_layers_arm_and_head_actions_on_gaits_and_says_so():
    at_once = [c for c in (corpus.clip(6, i, repertoire=2) for i in range(120))
               if any(a.get("at_once") for a in c["labels"]["actions"])]
    assert len(at_once) >= 4
    for c in at_once:
        gait, layered = c["labels"]["actions"]
        assert layered["at_once"] and "at_once" not in gait
        assert gait["start_seconds"] <= layered["start_seconds"] < layered["end_seconds"] <= gait["end_seconds"]
        for line in c["captions"]:
            text = line.split("#")[0].lower()
            assert " while " in text or " as he " in text or " as she " in text or "at the same time" in text
    result = metrics.label_accuracy([c["joints"] for c in at_once], [c["labels"] for c in at_once])
    assert result["passed"] >= 0.9 * result["total"]
