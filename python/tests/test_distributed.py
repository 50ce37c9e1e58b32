"""Data-parallel training: ranks as separate processes on 127.0.0.1, tiny models."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import flowmotion
from flowmotion.train import Distributed, free_port

from test_model import TINY, write_dataset

KILL_TIMEOUT = 3.0  # seconds after which a dead rank ends the others, in the test that kills one
TIMEOUT = 30.0  # elsewhere: long enough that a starved rank on a loaded machine is not taken for dead
HANG_GUARD = 120  # a rank still running after this many seconds has hung

# One rank, its arguments as JSON in argv[1]; it prints nothing and exits 1 with the error on stderr.
RANK_SCRIPT = """
import json, sys
import flowmotion
from flowmotion.train import Distributed
a = json.loads(sys.argv[1])
distributed = Distributed(**a.pop("distributed")) if "distributed" in a else None
flowmotion.train(a.pop("data"), a.pop("out"), distributed=distributed, **a)
"""


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return write_dataset(tmp_path_factory.mktemp("distributed") / "data")


def start_rank(data, out, rank=None, world_size=2, port=None, timeout=TIMEOUT, **options):
    arguments = dict(TINY, data=str(data), out=str(out), dropout=0.0, **options)
    if rank is not None:
        arguments["distributed"] = dict(world_size=world_size, rank=rank, master=f"127.0.0.1:{port}", timeout=timeout)
    return subprocess.Popen([sys.executable, "-c", RANK_SCRIPT, json.dumps(arguments)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def finish(process):
    _, stderr = process.communicate(timeout=HANG_GUARD)
    return process.returncode, stderr


def run_ranks(data, out, world_size, ranks_options=None, **options):
    port = free_port()
    ranks_options = ranks_options or [{}] * world_size
    processes = [start_rank(data, out, rank, world_size, port, **options, **ranks_options[rank])
                 for rank in range(world_size)]
    return [finish(p) for p in processes]


def features(checkpoint):
    (motion,) = flowmotion.Generator.load(checkpoint).generate("a person walks forward", seconds=2.0, seed=3, steps=4)
    return motion.features


def losses(log):
    return [json.loads(line)["loss"] for line in open(log) if '"generator"' in line]


def test_two_ranks_resumed_train_the_weights_one_process_trains(data, tmp_path):
    steps = dict(steps=4, batch_size=4, seed=5, log_every=1)
    assert finish(start_rank(data, tmp_path / "one.pt", **steps))[0] == 0
    # Two ranks stop half way and resume from rank 0's checkpoint.
    results = run_ranks(data, tmp_path / "two.pt", 2, ranks_options=[{}, {"log": str(tmp_path / "rank1.log")}],
                        **dict(steps, steps=2))
    results += run_ranks(data, tmp_path / "two.pt", 2, resume=str(tmp_path / "two.pt"), **steps)
    assert [code for code, _ in results] == [0] * 4, results
    assert not os.path.exists(tmp_path / "rank1.log")  # rank 0 alone writes the log and the checkpoint
    np.testing.assert_allclose(features(tmp_path / "two.pt"), features(tmp_path / "one.pt"), rtol=0, atol=1e-4)
    np.testing.assert_allclose(losses(str(tmp_path / "two.pt") + ".log.jsonl"),
                               losses(str(tmp_path / "one.pt") + ".log.jsonl"), rtol=1e-5)
    # The comparison can tell runs apart: another global batch size trains other weights.
    assert finish(start_rank(data, tmp_path / "half.pt", **dict(steps, batch_size=2)))[0] == 0
    assert not np.allclose(features(tmp_path / "half.pt"), features(tmp_path / "one.pt"), atol=1e-4)


def test_two_ranks_reflow_as_one_process_does(data, tmp_path):
    # A tiny one-pass teacher: trained, then its guidance distilled.
    for out, teacher in (("teacher.pt", {}), ("one-pass.pt", {"guidance_teacher": str(tmp_path / "teacher.pt")})):
        assert finish(start_rank(data, tmp_path / out, steps=2, batch_size=4, **teacher))[0] == 0
    reflow = dict(steps=2, batch_size=4, seed=5, reflow_teacher=str(tmp_path / "one-pass.pt"), reflow_teacher_steps=3)
    assert finish(start_rank(data, tmp_path / "one.pt", **reflow))[0] == 0
    results = run_ranks(data, tmp_path / "two.pt", 2, **reflow)
    assert [code for code, _ in results] == [0, 0], results
    np.testing.assert_allclose(features(tmp_path / "two.pt"), features(tmp_path / "one.pt"), rtol=0, atol=1e-4)


def test_ranks_with_different_seeds_refuse_to_start(data, tmp_path):
    results = run_ranks(data, tmp_path / "m.pt", 2, ranks_options=[{"seed": 0}, {"seed": 1}], steps=2, batch_size=4)
    for code, stderr in results:
        assert code != 0
        assert "seed: rank 1 has 1, rank 0 has 0" in stderr, stderr
    assert not os.path.exists(tmp_path / "m.pt")


@pytest.mark.parametrize("killed", [1, 0])
def test_a_killed_rank_ends_the_others_naming_it(data, tmp_path, killed):
    port = free_port()
    out = tmp_path / "m.pt"
    processes = [start_rank(data, out, rank, 2, port, KILL_TIMEOUT, steps=1000000, batch_size=4, log_every=1,
                            checkpoint_every=1000000)
                 for rank in range(2)]
    log = str(out) + ".log.jsonl"
    deadline = time.monotonic() + HANG_GUARD
    while not (os.path.exists(log) and losses(log)):  # the generator's steps are under way
        assert time.monotonic() < deadline and all(p.poll() is None for p in processes), "training did not start"
        time.sleep(0.1)
    processes[killed].send_signal(signal.SIGKILL)
    processes[killed].wait()
    code, stderr = finish(processes[1 - killed])
    assert code != 0
    named = "rank 1 stopped responding" if killed == 1 else "the master (rank 0 at 127.0.0.1"
    assert named in stderr, stderr


# A rank under torchrun: its environment says which (argv[1]: the arguments as JSON, as RANK_SCRIPT's).
TORCHRUN_SCRIPT = """
import json, os, sys
import flowmotion
from flowmotion.train import Distributed
a = json.loads(sys.argv[1])
flowmotion.train(a.pop("data"), a.pop("out"), distributed=Distributed.from_environment(os.environ), **a)
"""
# Debian's torchrun 1.13 under Python 3.11 needs its redirects and tee set to a single stream: its parser
# of the default "0" looks the value up by iterating the Std flags, which 3.11 no longer yields for 0.
TORCHRUN_PYTHON_311 = ["--redirects", "1", "--tee", "1"]


@pytest.mark.skipif(shutil.which("torchrun") is None, reason="torchrun (python3-torch, scripts/setup.sh) is absent")
def test_two_ranks_under_torchrun_train_the_weights_one_process_trains(data, tmp_path):
    steps = dict(steps=3, batch_size=4, seed=5)
    assert finish(start_rank(data, tmp_path / "one.pt", **steps))[0] == 0
    script = tmp_path / "rank.py"
    script.write_text(TORCHRUN_SCRIPT)
    arguments = dict(TINY, data=str(data), out=str(tmp_path / "two.pt"), dropout=0.0, **steps)
    result = subprocess.run(["torchrun", *TORCHRUN_PYTHON_311, "--log_dir", str(tmp_path / "logs"), "--nnodes", "1",
                             "--nproc_per_node", "2", "--master_addr", "127.0.0.1", "--master_port", str(free_port()),
                             str(script), json.dumps(arguments)], capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0, result.stderr
    log = [json.loads(line) for line in open(str(tmp_path / "two.pt") + ".log.jsonl")]
    assert log[-1]["communication_seconds"] > 0  # two ranks joined: they waited for each other's sums
    np.testing.assert_allclose(features(tmp_path / "two.pt"), features(tmp_path / "one.pt"), rtol=0, atol=1e-4)


def test_torchrun_environment():
    assert Distributed.from_environment({}) is None
    plain = {"WORLD_SIZE": "4", "RANK": "2", "LOCAL_RANK": "0", "MASTER_ADDR": "10.0.0.1", "MASTER_PORT": "29400",
             "GLOO_SOCKET_IFNAME": "eth1"}
    assert Distributed.from_environment(plain).options() == dict(
        world_size=4, rank=2, master_addr="10.0.0.1", master_port=29400, timeout=60.0, interface="eth1")
    # Under torchrun's static rendezvous its agent hosts the store; the ranks use torch's prefix.
    agent = dict(plain, TORCHELASTIC_USE_AGENT_STORE="True", TORCHELASTIC_RESTART_COUNT="1")
    assert Distributed.from_environment(agent).options()["agent_store_prefix"] == "/worker/attempt_1"
    with pytest.raises(ValueError, match="MASTER_PORT"):
        Distributed.from_environment({"WORLD_SIZE": "2", "RANK": "0", "MASTER_ADDR": "h"})
    with pytest.raises(ValueError, match="ADDR:PORT"):
        Distributed(2, 0, "no-port").options()
