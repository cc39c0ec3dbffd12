"""The terrain domain: Tobler's hiking time, the fractal maps, from_elevation against networkx, bad input."""
from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest

from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.routes import route_cost, shortest_route
from torchrl_grmpn.domains.terrain import (
    from_elevation,
    terrain,
    terrain_routes,
    terrain_sample,
    tobler_time,
    value_noise,
)
from torchrl_grmpn.graphs import keys as K


def _arrays(s):
    return [s.edges, s.cost, s.pos, np.array([s.goal]), s.demo_starts, s.x, s.expert_cost]


def _hand_tobler(d, dz):
    v = 6.0 * math.exp(-3.5 * abs(dz / d + 0.05))  # km/h
    return d / (v / 3.6)


def test_registered_and_same_seed_same_bytes():
    assert get_generator("terrain") is terrain
    a, b, c = (terrain(np.random.default_rng(s), size=12) for s in (3, 3, 4))
    assert all(np.array_equal(x, y) for x, y in zip(_arrays(a), _arrays(b)))
    assert not np.array_equal(a.x, c.x)


def test_shapes_grid_and_units():
    H, W, a = 5, 7, 2.5
    s = terrain(np.random.default_rng(0), size=(H, W), cell_size=a, relief=30.0, num_demos=4)
    n = H * W
    assert s.pos.shape == (n, 2) and s.x.shape == (n, 1) and s.expert_cost.shape == s.cost.shape
    assert len(s.edges) == 2 * (H * (W - 1) + W * (H - 1) + 2 * (H - 1) * (W - 1))  # 8-connected, both ways
    r, c = np.divmod(np.arange(n), W)
    np.testing.assert_array_equal(s.pos, np.stack([r, c], -1) * a)  # row-major, metres
    np.testing.assert_allclose(s.cost, np.linalg.norm(s.pos[s.edges[:, 1]] - s.pos[s.edges[:, 0]], axis=1))
    assert set(np.round(s.cost / a, 9)) == {1.0, round(math.sqrt(2), 9)}
    assert 0.0 <= s.x.min() and s.x.max() <= 30.0  # the relief bounds the height range
    assert len(set(s.demo_starts.tolist()) | {s.goal}) == 5


def test_relief_range_is_drawn_per_map_and_noise_is_stationary_in_cells():
    spans = [np.ptp(terrain(np.random.default_rng(i), size=16, relief=(10.0, 90.0)).x) for i in range(20)]
    assert min(spans) < 30.0 < max(spans) <= 90.0
    small = np.abs(np.diff(value_noise(np.random.default_rng(0), 16), axis=1)).mean()
    large = np.abs(np.diff(value_noise(np.random.default_rng(0), 128), axis=1)).mean()
    assert 0.5 < small / large < 2.0  # the same slopes at any map size


def test_tobler_by_hand_on_a_2x2_map():
    z = np.array([[0.0, 1.0], [2.0, 3.0]])
    s = terrain_sample(z, cell_size=1.0, goal=3)
    want = {}
    for (u, v) in s.edges.tolist():
        (ru, cu), (rv, cv) = divmod(u, 2), divmod(v, 2)
        want[(u, v)] = _hand_tobler(math.hypot(ru - rv, cu - cv), z[rv, cv] - z[ru, cu])
    got = dict(zip(map(tuple, s.edges.tolist()), s.expert_cost.tolist()))
    assert got.keys() == want.keys()
    for e in want:
        assert got[e] == pytest.approx(want[e], rel=1e-12)
    assert got[(0, 3)] == pytest.approx(math.sqrt(2) / (6 * math.exp(-3.5 * (3 / math.sqrt(2) + 0.05)) / 3.6))


def test_anisotropic_uphill_is_slower_than_downhill():
    assert tobler_time(10.0, 2.0) > tobler_time(10.0, -2.0)
    # symmetric about the fastest slope (-5%), not about 0
    assert tobler_time(10.0, 1.0) == pytest.approx(tobler_time(10.0, -2.0))
    s = terrain(np.random.default_rng(1), size=10)
    t = dict(zip(map(tuple, s.edges.tolist()), s.expert_cost))
    dz = s.x[s.edges[:, 1], 0] - s.x[s.edges[:, 0], 0]
    up = s.edges[dz > 1e-9]
    assert len(up) > 100
    assert all(t[(u, v)] > t[(v, u)] for u, v in up.tolist())


def test_from_elevation_labels_match_networkx_shortest_paths():
    rng = np.random.default_rng(0)
    z = rng.uniform(0.0, 8.0, size=(4, 6))
    goal = 9
    g = from_elevation(z, cell_size=2.0, goal=goal)
    assert g.batch_size == (1,)
    np.testing.assert_allclose(g.get(("graph", "x"))[0, :, 0].numpy(), z.reshape(-1), rtol=1e-6)
    G = nx.DiGraph()
    H, W = z.shape
    for r in range(H):
        for c in range(W):
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    if (dr or dc) and 0 <= r + dr < H and 0 <= c + dc < W:
                        d = 2.0 * math.hypot(dr, dc)
                        G.add_edge(r * W + c, (r + dr) * W + c + dc, t=_hand_tobler(d, z[r + dr, c + dc] - z[r, c]))
    want = nx.single_source_dijkstra_path_length(G.reverse(), goal, weight="t")
    dist = g.get(K.EXPERT_DIST)[0].double().numpy()
    np.testing.assert_allclose(dist, [want[i] for i in range(H * W)], rtol=1e-5)
    # the given cost is the horizontal length, the hidden one Tobler's time
    mask = g.get(K.NBR_MASK)[0]
    lengths = g.get(K.EDGE_COST)[0][mask].double().numpy()
    assert set(np.round(lengths, 5)) == {2.0, round(2 * math.sqrt(2), 5)}
    assert (g.get(("expert", "cost"))[0][mask].double().numpy() > lengths / (6 / 3.6) - 1e-4).all()


def test_naive_and_tobler_routes_around_a_peak():
    z = np.zeros((5, 5))
    z[1:4, 2] = 40.0  # a ridge across the straight line
    r = terrain_routes(z, (2, 0), (2, 4), cell_size=10.0)
    s = terrain_sample(z, 10.0, goal=14)
    assert r["naive_cost"] > r["optimal_cost"]
    assert 12 in r["naive"] and all(n not in r["optimal"] for n in (7, 12, 17))
    best = shortest_route(s.edges, s.expert_cost, 25, 10, 14)
    assert r["optimal_cost"] == pytest.approx(route_cost(s.edges, s.expert_cost, best))


@pytest.mark.parametrize("bad, match", [
    (np.array([[0.0, np.nan], [1.0, 2.0]]), "NaN"),
    (np.array([[0.0, np.inf], [1.0, 2.0]]), "NaN or inf"),
    (np.zeros(5), "2-D"),
    (np.zeros((2, 2, 2)), "2-D"),
    (np.zeros((1, 1)), "at least 2 cells"),
])
def test_from_elevation_refuses_bad_arrays(bad, match):
    with pytest.raises(ValueError, match=match):
        from_elevation(bad)


def test_from_elevation_refuses_bad_goal_and_cell_size():
    z = np.zeros((3, 3))
    with pytest.raises(ValueError, match="goal"):
        from_elevation(z, goal=9)
    with pytest.raises(ValueError, match="goal"):
        from_elevation(z, goal=(3, 0))
    with pytest.raises(ValueError, match="cell_size"):
        from_elevation(z, cell_size=0.0)
    with pytest.raises(TypeError, match="dtype"):
        from_elevation(np.ones((3, 3), dtype=bool))


@pytest.mark.parametrize("params, match", [
    ({"size": 1}, "size"),
    ({"relief": -1.0}, "relief"),
    ({"relief": (50.0, 10.0)}, "relief"),
    ({"octaves": 0}, "octaves"),
    ({"wavelength": 4.0, "octaves": 4}, "wavelength"),
    ({"persistence": 0.0}, "persistence"),
    ({"num_demos": -1}, "num_demos"),
    ({"cell_size": -2.0}, "cell_size"),
])
def test_terrain_refuses_bad_parameters(params, match):
    with pytest.raises(ValueError, match=match):
        terrain(np.random.default_rng(0), **params)


def test_tobler_time_refuses_zero_length():
    with pytest.raises(ValueError, match="d must"):
        tobler_time(0.0, 1.0)


def test_map_figure_of_a_labelled_batch_scores_each_route_in_hiking_time():
    import matplotlib.pyplot as plt

    from torchrl_grmpn.report.plots.hidden_plot import draw_routes, plot_terrain

    z = np.zeros((5, 5))
    z[1:4, 2] = 40.0
    g = from_elevation(z, cell_size=10.0, goal=14)
    ax = plot_terrain(g, start=10, learned=[10, 11, 12, 13, 14])
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(lab.startswith("naive") for lab in labels) and any(lab.startswith("learned") for lab in labels)
    routes = draw_routes(ax, np.zeros((25, 2)), terrain_sample(z, 10.0, goal=14), 10, learned=[10, 11, 12, 13, 14])
    assert (routes["learned_cost"] == pytest.approx(routes["naive_cost"])
            and routes["optimal_cost"] < routes["naive_cost"])
    plt.close(ax.figure)


def test_terrain_routes_refuse_a_start_off_the_map():
    with pytest.raises(ValueError, match="start"):
        terrain_routes(np.zeros((3, 3)), (3, 0), 0)
    with pytest.raises(ValueError, match="start"):
        terrain_routes(np.zeros((3, 3)), 9, 0)


@pytest.mark.parametrize("name, params, features", [("terrain", {"size": 6}, 1), ("terrain_types", {"size": 6}, 3),
                                                    ("prm2d_clearance", {"num_nodes": 30}, 8),
                                                    ("swamp", {"num_nodes": 12}, 0)])
def test_every_hidden_cost_generator_writes_a_dataset_with_its_expert_cost(tmp_path, name, params, features):
    import torchrl_grmpn as tg

    out = tg.data.generate(name, out=tmp_path / name, splits={"train": 3, "test": 2}, seed=0, progress=False, **params)
    b = tg.data.load(out).split("test")[0:2]  # train maps differ from test maps although pos and edges agree
    mask = b.get(K.NBR_MASK)
    hidden, given = b.get(("expert", "cost"))[mask], b.get(K.EDGE_COST)[mask]
    assert (hidden >= 0).all() and (hidden != given).any()
    keys = b.keys(include_nested=True)
    assert (("graph", "x") in keys) == (features > 0)
    if features:
        assert b.get(("graph", "x")).shape[-1] == features
