"""The baxter_clearance domain: the arm's clearance against FCL's distance, the sensors, the cost, bad input."""
from __future__ import annotations

import numpy as np
import pytest

from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.baxter.checkers import torch_checker
from torchrl_grmpn.domains.baxter.clearance_expert import arm_clearance, baxter_clearance, proximity_readings
from torchrl_grmpn.domains.baxter.generator import baxter_generator
from torchrl_grmpn.domains.baxter.scene import Scene, random_scene


def test_registered_same_seed_same_bytes_and_the_baxter_roadmap():
    assert get_generator("baxter_clearance") is baxter_clearance
    a, b = (baxter_clearance(np.random.default_rng(5), num_nodes=40, num_starts=5) for _ in range(2))
    for x, y in ((a.x, b.x), (a.expert_cost, b.expert_cost), (a.edges, b.edges)):
        assert np.array_equal(x, y)
    plain = baxter_generator(np.random.default_rng(5), num_nodes=40, num_starts=5)  # the same draws
    assert np.array_equal(a.edges, plain.edges) and np.array_equal(a.pos, plain.pos) and a.goal == plain.goal


def test_cost_between_the_length_and_1_plus_lambda_times_it_symmetric_and_the_penalty_matters():
    s = baxter_clearance(np.random.default_rng(1), num_nodes=60, num_starts=5, weight=3.0)
    assert (s.expert_cost >= s.cost - 1e-9).all() and (s.expert_cost <= 4.0 * s.cost + 1e-9).all()
    assert (s.expert_cost > 1.05 * s.cost).mean() > 0.2
    c = dict(zip(map(tuple, s.edges.tolist()), s.expert_cost.tolist()))
    assert all(c[(u, v)] == c[(v, u)] for u, v in c)


def test_clearance_is_zero_in_collision_and_grows_away_from_the_tables():
    scene = random_scene(np.random.default_rng(2))
    chk = torch_checker("cpu", scene)
    q = np.random.default_rng(3).uniform(-1.5, 1.5, size=(200, 7))
    clr = arm_clearance(chk, q)
    hit = chk.check(q).numpy()
    assert (clr >= 0).all() and (clr == 0).any() and (clr > 0.1).any()
    assert hit[clr == 0].all()  # a covering sphere touches an obstacle: the checker calls it a collision
    empty = Scene(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 3)), np.zeros(0), np.zeros(0))
    assert np.isinf(arm_clearance(torch_checker("cpu", empty, force=True), q[:3])).all()


def test_sensors_read_capped_distances_that_are_not_the_clearance():
    scene = random_scene(np.random.default_rng(4))
    chk = torch_checker("cpu", scene, force=True)
    q = np.random.default_rng(5).uniform(-1.0, 1.0, size=(100, 7))
    x = proximity_readings(chk, q, max_range=0.3)
    assert x.shape == (100, 4) and (x >= 0).all() and (x <= 0.3).all() and (x == 0.3).any()
    far = proximity_readings(chk, q, max_range=5.0)  # uncapped: still not the arm's clearance
    assert np.abs(far.min(1) - arm_clearance(chk, q)).max() > 0.05
    with pytest.raises(ValueError, match="links"):
        proximity_readings(chk, q, links=("no_such_link",))
    with pytest.raises(ValueError, match="max_range"):
        proximity_readings(chk, q, max_range=0.0)


@pytest.mark.parametrize("kwargs, match", [({"weight": -1.0}, "weight"), ({"scale": 0}, "scale"),
                                           ({"cost_points": 1}, "cost_points"), ({"expert": "ompl"}, "torch")])
def test_bad_parameters_name_themselves(kwargs, match):
    with pytest.raises(ValueError, match=match):
        baxter_clearance(np.random.default_rng(0), num_nodes=30, num_starts=5, **kwargs)
