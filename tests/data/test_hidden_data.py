"""Datasets that hold node/edge features and a hidden expert cost; the old generators' bytes unchanged."""
from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains.registry import GraphSample, register_generator
from torchrl_grmpn.graphs import keys as K

# sha256 of the manifest's file digests of generate(gen, splits={"train": 5, "test": 3}, seed=7, **params),
# computed before the hidden-cost fields existed: a generator that gives none of them writes the same bytes
GOLDEN = {
    ("maze", (("size", 8),)): "2f607246da7ea18a4786057bdcbc74d681d5c5d9084a5a540396bd5c387a93c0",
    ("irregular", ()): "1cbfe8ed43a32575117093a2df3dafd925408ef620549e683953b547df18a47c",
    ("gridworld", (("size", 8),)): "7a9958054b86b66f697e3f168826de33e9b8a66d7100a57aeb2a4c8a19a1cca7",
    ("knn", ()): "8d7f1b97a4cd7e594ec69cc1bd9931ecb92c4964ad7d173a94fb7df5e5a6ea9d",
}


@pytest.mark.parametrize("gen, params", list(GOLDEN))
def test_the_old_generators_write_the_same_bytes(tmp_path, gen, params):
    path = tg.data.generate(gen, tmp_path / gen, splits={"train": 5, "test": 3}, seed=7, progress=False, **dict(params))
    man = json.loads((path / "manifest.json").read_text())
    assert hashlib.sha256(json.dumps(man["files"], sort_keys=True).encode()).hexdigest() == GOLDEN[gen, params]
    ds = tg.data.load(path)
    assert not ds.has(K.EXPERT_COST) and not ds.has(K.NODE_X) and ds.has(K.EDGE_COST)


@register_generator("test-hidden-toy")
def _toy(rng: np.random.Generator, n: int = 6, hidden: bool = True) -> GraphSample:
    """A random directed graph with duplicates and self-loops, node and edge features, a hidden cost."""
    m = 3 * n
    edges = np.stack([rng.integers(0, n, m), rng.integers(0, n, m)], -1)
    edges = np.concatenate([edges, np.stack([np.arange(n - 1), np.arange(1, n)], -1)])  # a path to the goal
    cost = rng.choice([1.0, 2.0], len(edges))  # ties between duplicates: the first listed is kept
    return GraphSample(
        edges, cost, rng.random((n, 2)), goal=n - 1, demo_starts=np.array([0]),
        x=rng.random((n, 3)), edge_attr=rng.random((len(edges), 2)),
        expert_cost=rng.random(len(edges)) * 10 if hidden else None,
    )


def _reference(sample: GraphSample, N: int, Kk: int):
    g = tg.graphs.from_edge_list(sample.edges, len(sample.pos), goal=sample.goal, cost=sample.cost, pos=sample.pos,
                                 expert_cost=sample.expert_cost, x=sample.x, edge_attr=sample.edge_attr)
    return tg.graphs.with_expert(tg.graphs.pad(g, N, Kk))


def test_collate_lays_the_per_edge_arrays_on_the_slots_of_from_edge_list():
    rng = np.random.default_rng(0)
    samples = [_toy(rng, n=int(rng.integers(3, 8))) for _ in range(5)]
    td = collate(samples)
    _, N, Kk = td.get(K.NBR).shape
    for i, s in enumerate(samples):
        ref = _reference(s, N, Kk)
        for key in (K.NBR, K.NBR_MASK, K.EDGE_COST, K.EXPERT_COST, K.EDGE_ATTR, K.NODE_X, K.EXPERT_DIST,
                    K.EXPERT_ACTION, K.EXPERT_OPTIMAL):
            assert torch.equal(td.get(key)[i], ref.get(key)[0]), (i, key)
    # the labels are those of the hidden cost, not of the given one
    assert not torch.equal(td.get(K.EXPERT_DIST), tg.graphs.cost_to_go(td.exclude(K.EXPERT)).float())


def test_a_hidden_cost_dataset_round_trips_and_its_manifest_lists_the_keys(tmp_path):
    path = tg.data.generate("test-hidden-toy", tmp_path / "h", splits={"train": 4, "test": 2}, seed=1, progress=False)
    man = json.loads((path / "manifest.json").read_text())
    assert {"graph/x", "graph/edge_attr", "expert/cost", "expert/dist"} <= set(man["keys"])
    ds = tg.data.load(path)
    assert ds.has(K.EXPERT_COST) and ds.has(K.NODE_X) and ds.has(K.EDGE_ATTR) and ds.has(K.GOAL)
    batch = ds.split("test")[:]
    tg.graphs.check_graph_batch(batch)
    relabel = tg.graphs.with_expert(batch.exclude(K.EXPERT_DIST, K.EXPERT_ACTION, K.EXPERT_OPTIMAL).clone())
    assert torch.equal(relabel.get(K.EXPERT_ACTION), batch.get(K.EXPERT_ACTION))
    again = tg.data.generate("test-hidden-toy", tmp_path / "h2", splits={"train": 4, "test": 2}, seed=1, progress=False)
    assert json.loads((again / "manifest.json").read_text())["files"] == man["files"]  # same seed, same bytes


def test_samples_must_agree_on_the_optional_fields():
    rng = np.random.default_rng(1)
    a, b = _toy(rng), _toy(rng, hidden=False)
    with pytest.raises(ValueError, match="every sample must give expert_cost or none may"):
        collate([a, b])
    bad = _toy(rng)
    bad.expert_cost = bad.expert_cost[:-1]
    with pytest.raises(ValueError, match=r"sample 0: expert_cost must have shape \[E\]"):
        collate([bad])
    bad = _toy(rng)
    bad.expert_cost[0] = -1.0
    with pytest.raises(ValueError, match="expert_cost holds a negative"):
        collate([bad])
    bad = _toy(rng)
    bad.x = bad.x[:-1]
    with pytest.raises(ValueError, match=r"x must have shape \[N, F\]"):
        collate([bad])
    c, d = _toy(rng), _toy(rng)
    d.edge_attr = np.zeros((len(d.edges), 5))
    with pytest.raises(ValueError, match="edge_attr of different widths"):
        collate([c, d])
    bad = _toy(rng)
    bad.x[0, 0] = np.nan
    with pytest.raises(ValueError, match="x holds NaN"):
        collate([bad])
