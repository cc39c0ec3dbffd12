import pytest
import torch
from torchrl.data.datasets import load_dataset

import torchrl_grmpn as tg


@pytest.fixture(scope="module")
def maze_path(tmp_path_factory):
    root = tmp_path_factory.mktemp("ds")
    return tg.data.generate("maze", root / "m", splits={"train": 20, "val": 4, "test": 6}, size=10, progress=False)


@pytest.fixture(scope="module")
def mixed_path(tmp_path_factory):
    root = tmp_path_factory.mktemp("mixed")
    # training graphs of 10 and 60 nodes in one split: padding waste > 1.5
    return tg.data.generate(
        "irregular", root / "i", splits={"train": 12, "test": 2},
        split_params={"test": {"num_nodes": 60}}, num_nodes=10, kind="sparse", progress=False,
    )


def test_indexing(maze_path):
    ds = tg.data.load(maze_path)
    assert len(ds) == 20 and ds.splits == ["test", "train", "val"]
    assert ds[0].batch_size == torch.Size([1])
    assert ds[2:5].batch_size == torch.Size([3])
    assert ds[torch.tensor([1, 7])].batch_size == torch.Size([2])
    assert torch.equal(ds[7]["graph", "nbr"][0], ds[torch.tensor([1, 7])]["graph", "nbr"][1])
    assert not ds[0].is_memmap()
    with pytest.raises(IndexError):
        ds[20]
    with pytest.raises(ValueError, match="available"):
        ds.split("holdout")
    tg.graphs.check_graph_batch(ds.split("test").get(slice(0, 6), trim=True))


def test_torchrl_dataset_registration(maze_path):
    rb = load_dataset(f"grmpn:{maze_path}", split="val", batch_size=3)
    assert isinstance(rb, tg.data.GrMPNExperienceReplay)
    assert len(rb) == 4
    s = rb.sample()
    assert s.batch_size == torch.Size([3]) and ("expert", "action") in s.keys(include_nested=True)


def test_samplers(maze_path):
    rb = tg.data.replay_buffer(maze_path, batch_size=64, sampler="demo")
    s = rb.sample()
    slot = s["demo", "index"]
    starts = s["demo", "start"].gather(1, slot[:, None]).squeeze(1)
    assert (starts >= 0).all()
    assert s["demo", "mask"].gather(1, starts[:, None]).all()
    rb = tg.data.replay_buffer(maze_path, batch_size=5, sampler="graph_without_replacement")
    seen = torch.cat([rb.sample()["index"] for _ in range(4)])
    assert sorted(seen.tolist()) == list(range(20))


def test_buckets_when_padding_waste_is_large(tmp_path, mixed_path):
    a = tg.data.load(mixed_path).split("train")
    b = tg.data.load(mixed_path).split("test")
    both = tg.graphs.stack([a[:], b[:]])
    assert both["graph", "node_mask"].shape[1] == 60
    buckets = tg.data.size_buckets(torch.tensor([10] * 12 + [60] * 2))
    assert [len(x) for x in buckets] == [12, 2]
    rb = tg.data.replay_buffer(mixed_path, batch_size=4, sampler="bucket")
    assert rb.sample()["graph", "node_mask"].all()  # trimmed: 10-node graphs, no padding


def test_feeds_graph_planning_env(maze_path):
    envs = pytest.importorskip("torchrl_grmpn.envs")
    if not hasattr(envs, "GraphPlanningEnv"):
        pytest.skip("GraphPlanningEnv not built yet")
    from torchrl.envs.utils import check_env_specs

    gb = tg.data.load(maze_path).split("test")[:]
    env = envs.GraphPlanningEnv(graphs=gb, batch_size=[gb.batch_size[0]])
    check_env_specs(env)


def test_load_rejects_non_dataset(tmp_path):
    with pytest.raises(tg.data.ManifestError, match="manifest.json is missing"):
        tg.data.load(tmp_path)
    with pytest.raises(TypeError, match="path"):
        tg.data.load(3)
