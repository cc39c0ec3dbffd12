import json
import os
import signal
import subprocess
import sys
import time

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.data.manifest import ManifestError

SPLITS = {"train": 40, "val": 8, "test": 12}


def _gen(path, **kw):
    kw.setdefault("splits", SPLITS)
    kw.setdefault("size", 12)
    return tg.data.generate("maze", path, progress=False, **kw)


def test_same_seed_same_bytes_with_1_and_2_workers(tmp_path):
    a = json.loads((_gen(tmp_path / "a", workers=1) / "manifest.json").read_text())
    b = json.loads((_gen(tmp_path / "b", workers=2) / "manifest.json").read_text())
    assert a["files"] == b["files"] and len(a["files"]) > 10
    c = json.loads((_gen(tmp_path / "c", seed=1) / "manifest.json").read_text())
    assert c["files"] != a["files"]


def test_manifest_and_layout(tmp_path):
    path = _gen(tmp_path / "m", seed=3)
    man = json.loads((path / "manifest.json").read_text())
    assert man["generator"] == "maze" and man["seed"] == 3 and man["params"] == {"size": 12}
    assert man["counts"] == SPLITS
    assert all(len(d) == 64 for d in man["files"].values())
    td = tg.data.load(path).split("train")[:]
    for key in [("graph", "pos"), ("graph", "nbr"), ("expert", "dist"), ("expert", "action"), ("expert", "optimal"),
                ("demo", "mask"), ("lattice", "free"), "goal"]:
        assert key in td.keys(include_nested=True)
    tg.graphs.check_graph_batch(td)
    # labels are what with_expert gives on the stored graphs
    relabel = tg.graphs.with_expert(td.exclude("expert").clone())
    assert torch.equal(relabel["expert", "action"], td["expert", "action"])


def test_train_unique_against_val_and_test(tmp_path):
    # tiny mazes without decimation freedom collide often: 5x5 with decimation 0 -> few distinct mazes
    path = tg.data.generate("maze", tmp_path / "u", splits={"train": 30, "test": 5}, size=5, decimation=0.0,
                            progress=False)
    ds = tg.data.load(path)
    test = {bytes(x.numpy().tobytes()) for x in ds.split("test")[:]["lattice", "free"]}
    train = [bytes(x.numpy().tobytes()) for x in ds.split("train")[:]["lattice", "free"]]
    assert not test.intersection(train)


def test_split_params_override(tmp_path):
    path = tg.data.generate(
        "irregular", tmp_path / "i", splits={"train": 6, "test": 3}, split_params={"test": {"num_nodes": 25}},
        num_nodes=10, kind="sparse", progress=False,
    )
    ds = tg.data.load(path)
    assert ds.split("train")[:]["graph", "node_mask"].sum(-1).tolist() == [10] * 6
    assert ds.split("test")[:]["graph", "node_mask"].sum(-1).tolist() == [25] * 3


def test_corruption_is_detected(tmp_path):
    path = _gen(tmp_path / "m")
    f = path / "train" / "expert" / "dist.memmap"
    data = bytearray(f.read_bytes())
    data[0] ^= 1
    f.write_bytes(bytes(data))
    with pytest.raises(ManifestError, match="sha256 of train/expert/dist.memmap"):
        tg.data.load(path)


def test_existing_output(tmp_path):
    path = _gen(tmp_path / "m")
    assert _gen(tmp_path / "m") == path  # same config: kept
    with pytest.raises(FileExistsError, match="overwrite"):
        _gen(tmp_path / "m", seed=5)
    _gen(tmp_path / "m", seed=5, overwrite=True)
    assert tg.data.load(path).manifest["seed"] == 5


def test_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="exactly one"):
        tg.data.generate("maze", tmp_path / "x", num=3, splits={"train": 3})
    with pytest.raises(ValueError, match="unknown generator"):
        tg.data.generate("nope", tmp_path / "x", num=3)
    with pytest.raises(ValueError, match="split_params"):
        tg.data.generate("maze", tmp_path / "x", num=3, split_params={"test": {}})
    with pytest.raises(TypeError, match="params"):
        tg.data.generate("maze", tmp_path / "x", num=3, size=object())


_KILL_SCRIPT = """
import sys, torchrl_grmpn as tg
tg.data.generate("irregular", sys.argv[1], num=200000, num_nodes=100, kind="dense", progress=False)
"""


def test_killed_run_leaves_no_dataset_and_rerun_succeeds(tmp_path):
    out = tmp_path / "k"
    proc = subprocess.Popen([sys.executable, "-c", _KILL_SCRIPT, str(out)])
    deadline = time.time() + 60
    while not list(tmp_path.glob(".k.tmp-*")) and time.time() < deadline:
        time.sleep(0.1)
    time.sleep(0.5)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert list(tmp_path.glob(".k.tmp-*")), "the run should have started writing"
    assert not out.exists()
    with pytest.raises(ManifestError):
        tg.data.load(out)
    tg.data.generate("irregular", out, num=4, num_nodes=10, progress=False)
    assert len(tg.data.load(out)) == 4
    assert not list(tmp_path.glob(".k.tmp-*"))  # the stale folder was cleaned


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_chunks_with_fewer_demo_starts_than_the_first_are_padded(tmp_path, seed):
    # issue 39: the store was shaped by the first chunk's demo starts; a later chunk with another count raised
    path = tg.data.generate("maze", tmp_path / "m", size=4, cost="gppn", num=2, chunk_size=1, seed=seed,
                            progress=False)
    whole = tg.data.generate("maze", tmp_path / "w", size=4, cost="gppn", num=2, seed=seed, progress=False)
    a, b = tg.data.load(path).split("train")[0:2], tg.data.load(whole).split("train")[0:2]
    assert torch.equal(a["demo", "start"], b["demo", "start"]) and torch.equal(a["demo", "mask"], b["demo", "mask"])
    assert (a["demo", "start"] == -1).any()  # the chunks did differ in their counts
