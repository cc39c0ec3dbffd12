import networkx as nx
import numpy as np
import pytest
from scipy.ndimage import label

from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.maze import dfs_maze, grid_to_graph, gridworld, maze, vin_gridworld


def _connected(free):
    _, n = label(free, structure=np.ones((3, 3), dtype=int))
    return n == 1


@pytest.mark.parametrize("size", [12, 15, 16, 20, 28])
def test_dfs_maze_is_connected_and_keeps_pillars(size):
    for seed in range(5):
        m = dfs_maze(np.random.default_rng(seed), size)
        assert m.shape == (size, size)
        assert _connected(m)
        assert not m[1::2, 1::2].any()  # odd/odd lattice pillars stay walls
        assert m[::2, ::2].all()  # every lattice cell is carved


def test_decimation_rate_controls_walls():
    rng = np.random.default_rng(0)
    none, full = dfs_maze(rng, 16, 0.0), dfs_maze(rng, 16, 1.0)
    assert full.sum() > none.sum()
    # a perfect DFS maze on the 8x8 cell lattice: 64 cells + 63 carved walls
    assert none.sum() == 64 + 63
    assert full.sum() == 256 - 64  # everything but the pillars
    with pytest.raises(ValueError, match="decimation"):
        dfs_maze(rng, 8, 1.5)


def test_grid_to_graph_moore_costs_and_goal():
    free = np.ones((3, 3), dtype=bool)
    free[1, 1] = False
    g = grid_to_graph(free, goal=(2, 2), cost="vin")
    assert len(g.pos) == 8 and g.goal == 7
    assert g.pos[7].tolist() == [2.0, 2.0]
    G = nx.DiGraph()
    G.add_weighted_edges_from([(int(a), int(b), float(c)) for (a, b), c in zip(g.edges, g.cost)])
    assert G[0][1]["weight"] == 1.0 and G[0][3]["weight"] == 1.0
    assert 4 not in G[0]  # (0,0)->(2,2)? not a neighbour
    assert np.isclose(G[1][3]["weight"], np.sqrt(2))  # (0,1)->(1,0) diagonal
    assert np.all(grid_to_graph(free, goal=7).cost == 1.0)
    with pytest.raises(ValueError, match="goal"):
        grid_to_graph(free, goal=(1, 1))
    with pytest.raises(ValueError, match="cost"):
        grid_to_graph(free, goal=0, cost="manhattan")
    with pytest.raises(ValueError, match="free"):
        grid_to_graph(np.ones(4, dtype=bool), goal=0)


def test_maze_sample_contract():
    s = get_generator("maze")(np.random.default_rng(3), size=16)
    free = s.extra["lattice_free"]
    assert free.shape == (16, 16) and free.dtype == bool
    assert len(s.pos) == free.sum()
    rows, cols = np.nonzero(free)
    assert (s.pos == np.stack([rows, cols], -1)).all()
    assert len(s.demo_starts) == 7 and len(set(s.demo_starts.tolist())) == 7 and s.goal not in s.demo_starts


def test_expert_labels_agree_with_networkx():
    samples = [maze(np.random.default_rng(i), size=12, cost=c) for i, c in zip(range(6), ["gppn", "vin"] * 3)]
    grid = [gridworld(np.random.default_rng(i), size=10) for i in range(4)]
    _check_against_networkx(samples)
    _check_against_networkx(grid)


def _check_against_networkx(samples):
    td = collate(samples)
    for b, s in enumerate(samples):
        G = nx.DiGraph()
        G.add_nodes_from(range(len(s.pos)))
        G.add_weighted_edges_from([(int(v), int(u), float(c)) for (u, v), c in zip(s.edges, s.cost)])  # reversed
        ref = nx.single_source_dijkstra_path_length(G, s.goal)
        dist = td["expert", "dist"][b]
        for node in range(len(s.pos)):
            if node in ref:
                assert abs(float(dist[node]) - ref[node]) < 1e-4
            else:
                assert not np.isfinite(float(dist[node]))
        # the expert action realises the cost-to-go
        nbr, act, cost = td["graph", "nbr"][b], td["expert", "action"][b], td["graph", "edge_cost"][b]
        for node in ref:
            if node != s.goal:
                a = int(act[node])
                assert abs(float(cost[node, a]) + ref[int(nbr[node, a])] - ref[node]) < 1e-4


def test_demo_mask_marks_the_demonstrated_paths():
    s = maze(np.random.default_rng(5), size=12)
    td = collate([s])
    mask = td["demo", "mask"][0]
    assert mask[s.demo_starts].all() and not mask[s.goal]
    # every marked node is a start or the expert successor of a marked node
    nbr, act = td["graph", "nbr"][0], td["expert", "action"][0]
    succ = {int(nbr[i, act[i]]) for i in mask.nonzero().flatten().tolist()}
    for i in mask.nonzero().flatten().tolist():
        assert i in succ or i in s.demo_starts.tolist()


def test_gridworld_border_and_starts_reach_goal():
    for seed in range(5):
        free = vin_gridworld(np.random.default_rng(seed), 16)
        assert not free[0].any() and not free[:, -1].any()
        s = gridworld(np.random.default_rng(seed), size=16)
        td = collate([s])
        assert np.isfinite(td["expert", "dist"][0, s.demo_starts].numpy()).all()
