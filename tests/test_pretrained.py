"""The shipped checkpoints load (weights only) and plan on a graph of their domain."""
import json
import re

import numpy as np
import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.pretrained import PRETRAINED_DIR


def _expert_batch(samples):
    return tg.graphs.with_expert(tg.graphs.stack([
        tg.graphs.from_edge_list(s.edges, len(s.pos), goal=s.goal, cost=s.cost, pos=s.pos) for s in samples]))


def test_index_lists_every_shipped_checkpoint():
    names = tg.list_pretrained()
    index = json.loads((PRETRAINED_DIR / "index.json").read_text()) if names else {}
    assert sorted(index) == names
    for entry in index.values():
        assert entry["trained_by"].startswith(("grmpn train trainer=", "python -m torchrl_grmpn.trainers.generalist",
                                               "grmpn generalist"))


@pytest.mark.parametrize("name", [n for n in tg.list_pretrained() if "maze" in n])
def test_maze_checkpoints_beat_random_on_a_fresh_maze(name):
    from torchrl_grmpn.domains import get_generator

    size = int(re.search(r"maze(\d+)", name).group(1))
    gb = _expert_batch([get_generator("maze")(np.random.default_rng(100 + i), size=size) for i in range(4)])
    net = tg.load_pretrained(name)
    assert not net.training
    with torch.no_grad():
        metrics = tg.metrics.evaluate(net, gb, threshold=3.0)
    assert metrics["acc"] > 0.75


def test_the_deep_maze_checkpoint_plans_a_maze_twice_its_training_side_and_more_steps_do_not_hurt():
    """``grmpn-gn-maze16-deep`` (16x16 mazes), as the planner is (no anytime), on 32x32 mazes: Succ at 4x the hop
    eccentricity at least Succ at 1x, and at least 95% at ``steps="auto"``."""
    from torchrl_grmpn.domains import get_generator
    from torchrl_grmpn.modules.steps import hop_eccentricity

    gb = _expert_batch([get_generator("maze")(np.random.default_rng(300 + i), size=32) for i in range(3)])
    net = tg.load_pretrained("grmpn-gn-maze16-deep")
    ecc = hop_eccentricity(gb["graph", "nbr"], gb["graph", "nbr_mask"], gb["graph", "node_mask"], gb["goal"])
    succ = {k: tg.metrics.evaluate(net, gb, threshold=3.0, steps=k, anytime=False)["succ"] for k in (ecc, 4 * ecc)}
    assert succ[4 * ecc] >= succ[ecc]
    assert tg.metrics.evaluate(net, gb, threshold=3.0, steps="auto", anytime=False)["succ"] >= 0.95


def test_index_steps_become_the_loaded_default_k():
    """A model tested at more steps than it was built with loads with that k."""
    index = json.loads((PRETRAINED_DIR / "index.json").read_text()) if tg.list_pretrained() else {}
    with_steps = {name: e["steps"] for name, e in index.items() if "steps" in e}
    assert with_steps, "the maze checkpoints trained over a range of k record the k they were tested at"
    for name, steps in with_steps.items():
        net = tg.load_pretrained(name)
        assert net.steps == steps and net.anytime == index[name].get("anytime", False)


@pytest.mark.parametrize("name", [n for n in tg.list_pretrained() if "prm2d" in n])
def test_roadmap_checkpoints_reach_the_goal_on_fresh_roadmaps(name):
    from torchrl_grmpn.domains.prm2d import prm2d

    connection = "forest" if name.endswith("-forest") else "all"
    gb = _expert_batch([prm2d(np.random.default_rng([200, i]), num_nodes=120, connection=connection) for i in range(3)])
    with torch.no_grad():
        metrics = tg.metrics.evaluate(tg.load_pretrained(name), gb, threshold=0.1)
    assert metrics["succ"] > 0.8  # 0.92 (PRM*) and 0.99 (forest) on the 1000 test roadmaps of index.json
    if connection == "forest":
        assert metrics["acc"] > 0.9


@pytest.mark.parametrize("name", [n for n in tg.list_pretrained() if "baxter" in n])
def test_baxter_checkpoints_plan_on_fresh_roadmaps(name):
    """Fresh scenes and 300-node PRM* roadmaps (the training size): the greedy walk stays within 0.1 of optimal."""
    from torchrl_grmpn.domains.baxter import baxter_generator

    gb = _expert_batch([baxter_generator(np.random.default_rng([300, i]), num_nodes=300) for i in range(2)])
    with torch.no_grad():
        metrics = tg.metrics.evaluate(tg.load_pretrained(name), gb, threshold=0.1)
    assert metrics["acc"] > 0.75 and metrics["succ"] > 0.8  # 0.84 / 0.88 on the 80 test roadmaps of ~1200 nodes


def test_the_default_planner_plans_like_dijkstra_on_a_directed_weighted_graph_without_coordinates():
    """``grmpn-bf-general`` reads edge costs only: a graph of the user's with no positions at all plans."""
    import networkx as nx

    G = nx.gnm_random_graph(300, 900, seed=0, directed=True)
    for u, v in G.edges:
        G[u][v]["weight"] = 1.0 + (7 * u + v) % 5
    g = tg.graphs.with_expert(tg.graphs.from_networkx(G, goal=3, weight="weight"))
    assert g["graph", "pos"].shape[-1] == 0
    net = tg.load_pretrained("grmpn-bf-general")
    m = tg.metrics.evaluate(net, g, threshold=0.1)
    assert m["succ"] == 1.0 and m["acc"] > 0.99 and net.last_steps < G.number_of_nodes()
