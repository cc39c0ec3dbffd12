import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.ompl_expert import ompl_prm_star
from torchrl_grmpn.domains.baxter.prm import batched_prm
from torchrl_grmpn.domains.baxter.scene import random_scene
from torchrl_grmpn.domains.baxter.torch_checker import TorchChecker
from torchrl_grmpn.domains.registry import get_generator


def _cost(pos, edges, cost, s, g):
    A = sp.csr_matrix((cost, (edges[:, 0], edges[:, 1])), shape=(len(pos), len(pos)))
    return dijkstra(A, indices=s)[g]


def test_edges_are_fcl_free():
    scene = random_scene(np.random.default_rng(2))
    chk = TorchChecker(scene)
    pos, edges, cost = batched_prm(chk, 60, np.random.default_rng(0))
    fcl = FCLChecker(scene, arm=chk.arm)
    assert not fcl.check(pos).any()
    t = np.linspace(0, 1, 9)[1:-1]
    e = edges[:40]
    states = pos[e[:, 0], None] + t[None, :, None] * (pos[e[:, 1]] - pos[e[:, 0]])[:, None]
    assert not fcl.check(states.reshape(-1, 7)).any()
    assert np.allclose(cost, np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=-1))


def test_generator_seed_reproduces():
    gen = get_generator("baxter")
    a = gen(np.random.default_rng(11), num_nodes=40, num_starts=5)
    b = gen(np.random.default_rng(11), num_nodes=40, num_starts=5)
    assert np.array_equal(a.edges, b.edges) and np.array_equal(a.pos, b.pos) and a.goal == b.goal
    assert np.array_equal(a.demo_starts, b.demo_starts)
    assert a.pos.shape == (40, 7) and len(np.unique(a.demo_starts)) == 5


@pytest.mark.slow  # ~90 s on the shared 2-core machine (OMPL PRM* with the Python FCL checker)
def test_ompl_and_ours_give_comparable_path_costs():
    """Same scene, same start and goal: shortest path costs of both roadmaps agree within 2x."""
    scene = random_scene(np.random.default_rng(4))
    chk = TorchChecker(scene)
    fcl = FCLChecker(scene, arm=chk.arm)
    rng = np.random.default_rng(1)
    while True:  # a start and a goal far apart, free for both checkers
        q = chk.arm.sample(2, rng)
        if not chk.check(q).any() and np.linalg.norm(q[0] - q[1]) > 2.0:
            break
    ours = batched_prm(chk, 120, np.random.default_rng(0), fixed=q)
    ompl = ompl_prm_star(scene, 120, seed=0, fixed=q, checker=fcl)
    c_ours, c_ompl = _cost(*ours, 0, 1), _cost(*ompl, 0, 1)
    straight = np.linalg.norm(q[0] - q[1])
    assert np.isfinite(c_ours) and np.isfinite(c_ompl)
    assert c_ours >= straight - 1e-9 and c_ompl >= straight - 1e-9
    assert 0.5 < c_ours / c_ompl < 2.0
