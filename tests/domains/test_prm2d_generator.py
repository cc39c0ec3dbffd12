"""The prm2d generator: reproducible bytes, sane roadmaps, unreachable starts, OMPL agreement."""
import numpy as np
import pytest
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import connected_components, dijkstra

import torchrl_grmpn as tg
from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.prm2d import (
    BOX,
    build_roadmaps,
    ompl_available,
    ompl_roadmap,
    points_in_collision,
    prm2d,
    prm_star_k,
    random_scene,
    segments_in_collision,
)
from torchrl_grmpn.domains.prm2d.collision import as_obstacles, single_threaded
from torchrl_grmpn.modules.steps import suggest_steps


@pytest.fixture(autouse=True)
def _one_thread():
    with single_threaded():
        yield


def _graph(sample):
    return tg.graphs.from_edge_list(sample.edges, pos=sample.pos, cost=sample.cost, goal=sample.goal)


def _bytes(sample):
    arrays = [sample.edges, sample.cost, sample.pos, np.array([sample.goal]), sample.demo_starts]
    arrays += [sample.extra[k] for k in sorted(sample.extra)]
    return b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)


def test_registered():
    assert get_generator("prm2d") is prm2d


@pytest.mark.parametrize("planner", ["batched", "ompl"])
def test_same_seed_same_bytes(planner):
    if planner == "ompl" and not ompl_available():
        pytest.skip("ompl not installed")
    n = 200 if planner == "batched" else 40
    a = prm2d(np.random.default_rng(7), num_nodes=n, planner=planner)
    b = prm2d(np.random.default_rng(7), num_nodes=n, planner=planner)
    c = prm2d(np.random.default_rng(8), num_nodes=n, planner=planner)
    assert _bytes(a) == _bytes(b)
    assert _bytes(a) != _bytes(c)


def test_fixed_extra_shapes_and_types():
    rng = np.random.default_rng(0)
    samples = [prm2d(rng, num_nodes=60, max_obstacles=8) for _ in range(5)]
    for s in samples:
        assert {k: v.shape for k, v in s.extra.items()} == {
            "obstacle_params": (8, 5), "obstacle_kind": (8,), "obstacle_mask": (8,), "robot_radius": (1,)}
        assert s.edges.dtype == np.int64 and s.cost.dtype == np.float64 and s.pos.dtype == np.float64
    assert len({int(s.extra["obstacle_mask"].sum()) for s in samples}) > 1  # a different scene each time


@pytest.mark.parametrize("robot_radius", [0.0, 0.02])
def test_roadmap_statistics(robot_radius):
    rng = np.random.default_rng(3)
    n, k = 200, prm_star_k(200)
    largest = []
    for _ in range(5):
        s = prm2d(rng, num_nodes=n, robot_radius=robot_radius)
        obs = as_obstacles(s.extra["obstacle_params"], s.extra["obstacle_kind"], s.extra["obstacle_mask"])
        pos, e = torch.from_numpy(s.pos), s.edges
        assert s.pos.shape == (n, 2)
        assert ((s.pos >= robot_radius) & (s.pos <= 1 - robot_radius)).all()
        assert not points_in_collision(pos[None], *obs, robot_radius).any()
        assert (e[:, 0] != e[:, 1]).all()
        assert len(np.unique(e, axis=0)) == len(e)
        assert set(map(tuple, e)) == set(map(tuple, e[:, ::-1]))  # undirected
        np.testing.assert_allclose(s.cost, np.linalg.norm(s.pos[e[:, 1]] - s.pos[e[:, 0]], axis=1))
        hit = segments_in_collision(pos[e[:, 0]][None], pos[e[:, 1]][None], *obs, robot_radius, 0.005)
        assert not hit.any()
        deg = np.bincount(e[:, 0], minlength=n)
        assert deg.max() <= 2 * k and 0.5 * k < deg.mean() <= 2 * k
        adj = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        _, label = connected_components(adj, directed=False)
        largest.append(np.bincount(label).max() / n)
        start, goal = int(s.demo_starts[0]), s.goal
        assert start != goal and label[start] == label[goal]
    assert np.mean(largest) > 0.8


def _walled_sample(rng, start_side_of_goal: bool):
    # a wall across the whole square: two components
    params = np.array([[0.5, 0.5, 0.6, 0.02, 0.0]])
    m = build_roadmaps(params, np.array([BOX]), np.array([True]), 120, rng)[0]
    goal = int(np.flatnonzero(m.pos[:, 1] > 0.5)[0])
    far = np.flatnonzero(m.pos[:, 1] < 0.5)
    return m, goal, far


def test_disconnected_starts_labelled_unreachable():
    m, goal, far = _walled_sample(np.random.default_rng(0), False)
    g = tg.graphs.with_expert(tg.graphs.from_edge_list(m.edges, pos=m.pos, cost=m.cost, goal=goal))
    dist, action = g["expert", "dist"][0], g["expert", "action"][0]
    near = np.flatnonzero(m.pos[:, 1] > 0.5)
    assert torch.isinf(dist[far]).all() and (action[far] == -1).all()
    assert torch.isfinite(dist[near]).sum() > 0.9 * len(near)
    assert tg.graphs.shortest_path(g, int(far[0])) is None


def test_generator_can_draw_an_unreachable_start():
    # without the component restriction some demonstration starts cannot reach their goal, and the
    # expert says so; with it (the default) they always can
    rng = np.random.default_rng(1)
    kw = dict(num_nodes=40, min_obstacles=10, max_obstacles=12, box_half_extent=(0.1, 0.2))
    free = [prm2d(rng, start_in_goal_component=False, **kw) for _ in range(15)]
    dists = [tg.graphs.cost_to_go(_graph(s))[0, int(s.demo_starts[0])] for s in free]
    assert any(torch.isinf(d) for d in dists)
    kept = [prm2d(rng, **kw) for _ in range(15)]
    for s in kept:
        d = tg.graphs.cost_to_go(_graph(s))[0]
        reachable = torch.isfinite(d).sum() > 1
        assert not reachable or torch.isfinite(d[int(s.demo_starts[0])])


def _query_cost(m, a, b):
    # join the query points to their nearest milestones, then the roadmap's shortest path
    ia = int(np.argmin(np.linalg.norm(m.pos - a, axis=1)))
    ib = int(np.argmin(np.linalg.norm(m.pos - b, axis=1)))
    n = len(m.pos)
    adj = sp.csr_matrix((m.cost, (m.edges[:, 0], m.edges[:, 1])), shape=(n, n))
    d = dijkstra(adj, indices=ia)[ib]
    return np.linalg.norm(m.pos[ia] - a) + d + np.linalg.norm(m.pos[ib] - b)


@pytest.mark.skipif(not ompl_available(), reason="ompl not installed")
def test_shortest_paths_comparable_with_ompl():
    rng = np.random.default_rng(5)
    ratios = []
    for _ in range(3):
        s = random_scene(rng)
        ours = build_roadmaps(s.params, s.kind, s.mask, 150, rng)[0]
        ref = ompl_roadmap(s.params, s.kind, s.mask, 150, rng)
        assert ref.pos.shape == (150, 2)
        obs = as_obstacles(s.params, s.kind, s.mask)
        q = rng.random((60, 2))
        q = q[~points_in_collision(torch.from_numpy(q)[None], *obs)[0].numpy()]
        for a, b in zip(q[0::2], q[1::2]):
            c1, c2 = _query_cost(ours, a, b), _query_cost(ref, a, b)
            if np.isfinite(c1) and np.isfinite(c2) and np.linalg.norm(a - b) > 0.3:
                ratios.append(c1 / c2)
    ratios = np.array(ratios)
    assert len(ratios) >= 20
    assert 0.9 < np.median(ratios) < 1.1
    assert (np.abs(ratios - 1) < 0.25).mean() > 0.8


def test_suggest_steps_covers_expert_paths():
    rng = np.random.default_rng(2)
    gb = tg.graphs.with_expert(tg.graphs.stack([_graph(prm2d(rng, num_nodes=100)) for _ in range(3)]))
    k = suggest_steps(gb, margin=0)
    for b in range(3):
        for start in range(0, 100, 7):
            path = tg.graphs.shortest_path(gb, start, index=b)
            if path is not None:
                assert len(path) - 1 <= k
    assert suggest_steps(gb, mode="fewest", margin=0) <= k


def test_bad_arguments():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="planner"):
        prm2d(rng, planner="rrt")
    with pytest.raises(ValueError, match="num_nodes"):
        prm2d(rng, num_nodes=1)
    with pytest.raises(TypeError, match="rng"):
        prm2d(0)
    with pytest.raises(ValueError, match="free space"):
        prm2d(rng, num_nodes=10, min_obstacles=1, max_obstacles=1, box_half_extent=(1.0, 1.0), kinds=("box",))


def _lavalle_basic_prm(pos, free, k):
    """LaValle (2006) Fig. 5.25 written out: insert in order, try the k nearest earlier milestones nearest
    first, join across components only (union-find); ``free(i, j)`` is the local planner."""
    parent = list(range(len(pos)))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    edges = set()
    for i in range(1, len(pos)):
        d = np.linalg.norm(pos[:i] - pos[i], axis=1)
        for j in np.argsort(d, kind="stable")[:k]:
            if find(i) != find(int(j)) and free(int(j), i):
                parent[find(i)] = find(int(j))
                edges.add((int(j), i))
    return edges


def test_forest_connection_is_lavalles_basic_prm():
    rng = np.random.default_rng(0)
    scenes = [random_scene(rng) for _ in range(3)]  # one batch: each roadmap its own forest
    obstacles = [np.stack([getattr(s, a) for s in scenes]) for a in ("params", "kind", "mask")]
    n, k = 150, prm_star_k(150)
    forests = build_roadmaps(*obstacles, n, np.random.default_rng(1), connection="forest")
    fulls = build_roadmaps(*obstacles, n, np.random.default_rng(1), k=n - 1)
    for forest, full in zip(forests, fulls):
        np.testing.assert_array_equal(forest.pos, full.pos)  # the same milestones
        free = set(map(tuple, full.edges))  # every free pair: the local planner's answers
        expected = _lavalle_basic_prm(forest.pos, lambda a, b: (a, b) in free, k)
        got = {(int(a), int(b)) for a, b in forest.edges if a < b}
        assert got == expected
        adj = sp.coo_matrix((forest.cost, tuple(forest.edges.T)), shape=(n, n))
        components, _ = connected_components(adj, directed=False)
        assert len(got) == n - components  # a forest
        length = np.linalg.norm(forest.pos[forest.edges[:, 1]] - forest.pos[forest.edges[:, 0]], axis=1)
        np.testing.assert_allclose(forest.cost, length)


def test_forest_generator_reproducible_and_checked():
    a = prm2d(np.random.default_rng(4), num_nodes=120, connection="forest")
    b = prm2d(np.random.default_rng(4), num_nodes=120, connection="forest")
    assert _bytes(a) == _bytes(b)
    assert len(a.edges) // 2 < 120
    with pytest.raises(ValueError, match="connection"):
        prm2d(np.random.default_rng(0), connection="tree")
    with pytest.raises(ValueError, match="connection"):
        prm2d(np.random.default_rng(0), num_nodes=20, connection="forest", planner="ompl")
