"""The diffusion baseline through flowmotion.train / flowmotion.Generator and the CLI, on a tiny dataset."""

from __future__ import annotations

import json

import numpy as np
import pytest

import flowmotion
from flowmotion import cli

from test_model import CAPTIONS, TINY, write_dataset


@pytest.fixture(scope="module")
def diffusion_checkpoint(tmp_path_factory):
    root = tmp_path_factory.mktemp("diffusion")
    data = write_dataset(root / "data")
    losses = []
    result = flowmotion.train(data, root / "diffusion.pt", objective="diffusion", steps=40, batch_size=4,
                              learning_rate=2e-3, progress=lambda p: losses.append(p["loss"])
                              if p["phase"] == "generator" else None, **TINY)
    assert result["step"] == 40 and not result["cancelled"]
    assert np.mean(losses[-10:]) < 0.8 * np.mean(losses[:10]), losses
    return root / "diffusion.pt"


@pytest.fixture(scope="module")
def flow_checkpoint(tmp_path_factory):
    root = tmp_path_factory.mktemp("flow")
    flowmotion.train(write_dataset(root / "data"), root / "flow.pt", steps=1, batch_size=4, **TINY)
    return root / "flow.pt"


def test_ddim_and_ddpm_generate_finite_motions_of_the_right_shape(diffusion_checkpoint):
    generator = flowmotion.Generator.load(diffusion_checkpoint)
    assert generator.objective == "diffusion"
    totals = set()
    motions = generator.generate(CAPTIONS[:2], seconds=1.0, seed=2, n=2, progress=lambda done, total: totals.add(total))
    assert totals == {50}, "ddim with 50 steps is a diffusion checkpoint's default"
    assert [m.seed for m in motions] == [2, 3, 4, 5]
    assert all(m.features.shape == (20, 263) and np.isfinite(m.features).all() for m in motions)
    assert motions[0].joints.shape == (20, 22, 3)
    (ddpm,) = generator.generate(CAPTIONS[0], seconds=0.5, solver="ddpm", progress=lambda d, t: totals.add(t))
    assert 1000 in totals and ddpm.features.shape == (10, 263) and np.isfinite(ddpm.features).all()
    (ddim,) = generator.generate(CAPTIONS[0], seconds=0.5, solver="ddim", steps=7)
    assert np.isfinite(ddim.features).all()


def test_solver_and_objective_mismatches_are_value_errors(diffusion_checkpoint, flow_checkpoint):
    diffusion = flowmotion.Generator.load(diffusion_checkpoint)
    flow = flowmotion.Generator.load(flow_checkpoint)
    assert flow.objective == "target"
    with pytest.raises(ValueError, match="this diffusion checkpoint samples with ddpm or ddim"):
        diffusion.generate("a person walks", seconds=1.0, solver="euler", steps=2)
    with pytest.raises(ValueError, match="use euler, midpoint or heun"):
        flow.generate("a person walks", seconds=1.0, solver="ddim", steps=2)
    with pytest.raises(ValueError, match="leave time_exponent unset"):
        diffusion.generate("a person walks", seconds=1.0, steps=2, time_exponent=2.0)
    with pytest.raises(ValueError, match="steps must be 1000, got 100"):
        diffusion.generate("a person walks", seconds=1.0, solver="ddpm", steps=100)
    with pytest.raises(ValueError, match="objective"):
        flowmotion.train(flow_checkpoint.parent / "data", flow_checkpoint.parent / "m.pt", objective="ddpm")


def test_cli_trains_and_generates_a_diffusion_model(tmp_path, capsys):
    data = write_dataset(tmp_path / "data")
    model = tmp_path / "cli.pt"
    code = cli.main(["train", str(data), "--out", str(model), "--objective", "diffusion", "--steps", "3",
                     "--batch-size", "4", "--text-steps", "2", "--threads", "1", "--json"])
    # The CLI's network is the cpu preset: small enough for three steps here.
    assert code == cli.EXIT_OK, capsys.readouterr().err
    assert json.loads(capsys.readouterr().out)["step"] == 3
    out = tmp_path / "walk.npy"
    code = cli.main(["generate", "a person walks forward", "--model", str(model), "--seconds", "0.5",
                     "--solver", "ddim", "--steps", "3", "--out", str(out), "--json"])
    assert code == cli.EXIT_OK
    assert json.loads(capsys.readouterr().out)[0]["frames"] == 10
    assert np.load(out).shape == (10, 263) and np.isfinite(np.load(out)).all()
    code = cli.main(["generate", "a person walks", "--model", str(model), "--seconds", "0.5", "--solver", "heun",
                     "--out", str(out)])
    assert code == cli.EXIT_BAD_INPUT
    assert "ddpm or ddim" in capsys.readouterr().err
