"""The prm2d_clearance domain: the integrated clearance cost, exact capped range readings, bad input."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from torchrl_grmpn.domains import get_generator
from torchrl_grmpn.domains.prm2d import prm2d, random_scene
from torchrl_grmpn.domains.prm2d.clearance_expert import clearance_cost, prm2d_clearance, range_readings
from torchrl_grmpn.domains.prm2d.collision import clearance, single_threaded
from torchrl_grmpn.domains.prm2d.scene import BOX, DISC, Scene


@pytest.fixture(autouse=True)
def _one_thread():
    with single_threaded():
        yield


def _scene(rows, kinds):
    return Scene(np.asarray(rows, dtype=np.float64), np.asarray(kinds, dtype=np.int64), np.ones(len(kinds), dtype=bool))


def test_registered_same_seed_same_bytes_and_the_prm2d_roadmap():
    assert get_generator("prm2d_clearance") is prm2d_clearance
    a, b = (prm2d_clearance(np.random.default_rng(7), num_nodes=60) for _ in range(2))
    for x, y in ((a.x, b.x), (a.expert_cost, b.expert_cost), (a.edges, b.edges)):
        assert np.array_equal(x, y)
    plain = prm2d(np.random.default_rng(7), num_nodes=60)  # the same draws as prm2d
    assert np.array_equal(a.edges, plain.edges) and np.array_equal(a.pos, plain.pos) and a.goal == plain.goal
    np.testing.assert_array_equal(a.cost, plain.cost)


def test_cost_is_at_least_the_length_at_most_1_plus_lambda_times_it_and_symmetric():
    s = prm2d_clearance(np.random.default_rng(0), num_nodes=80, weight=3.0)
    assert (s.expert_cost >= s.cost - 1e-12).all() and (s.expert_cost <= 4.0 * s.cost + 1e-12).all()
    assert (s.expert_cost > 1.01 * s.cost).mean() > 0.3  # obstacles matter on many edges
    c = dict(zip(map(tuple, s.edges.tolist()), s.expert_cost.tolist()))
    assert all(c[(u, v)] == c[(v, u)] for u, v in c)


def test_cost_equals_the_length_without_or_far_from_obstacles():
    pos, edges = np.array([[0.0, 0.0], [0.2, 0.0], [0.05, 0.1]]), np.array([[0, 1], [1, 2], [2, 0]])
    length = np.linalg.norm(pos[edges[:, 1]] - pos[edges[:, 0]], axis=1)
    empty = Scene(np.zeros((2, 5)), np.zeros(2, dtype=np.int64), np.zeros(2, dtype=bool))
    np.testing.assert_allclose(clearance_cost(pos, edges, empty), length, rtol=1e-12)
    far = _scene([[0.95, 0.95, 0.03, 0.03, 0.0]], [DISC])  # over 1.1 away: exp(-22) of a penalty
    np.testing.assert_allclose(clearance_cost(pos, edges, far), length, rtol=1e-8)


def test_cost_by_hand_beside_a_wall_and_across_a_gradient():
    wall = _scene([[0.5, 0.0, 0.6, 0.02, 0.0]], [BOX])  # top face at y = 0.02
    lam, sigma = 2.0, 0.1
    c = clearance_cost(np.array([[0.1, 0.07], [0.9, 0.07]]), np.array([[0, 1]]), wall, lam, sigma)
    assert c[0] == pytest.approx(0.8 * (1 + lam * math.exp(-0.05 / sigma)), rel=1e-12)
    # climbing straight away from the wall: the integral of 1 + lam exp(-y/sigma) from 0.02 (clr 0) to 0.32
    c = clearance_cost(np.array([[0.5, 0.02], [0.5, 0.32]]), np.array([[0, 1]]), wall, lam, sigma, cost_resolution=1e-4)
    assert c[0] == pytest.approx(0.3 + lam * sigma * (1 - math.exp(-3.0)), rel=1e-6)


def test_range_readings_are_exact_and_capped():
    scene = random_scene(np.random.default_rng(3), min_obstacles=6, max_obstacles=8)
    pts = np.random.default_rng(4).random((40, 2))
    x = range_readings(pts, scene, num_rays=8, max_range=0.3)
    assert x.shape == (40, 8) and (x >= 0).all() and (x <= 0.3).all()
    # sphere tracing with the exact signed distance reaches the same first hit
    obstacles = [torch.from_numpy(v)[None] for v in (scene.params, scene.kind, scene.mask)]
    theta = 2 * np.pi * np.arange(8) / 8
    u = np.stack([np.cos(theta), np.sin(theta)], -1)
    t = np.zeros((40, 8))
    for _ in range(300):
        q = pts[:, None] + t[..., None] * u[None]
        sd = clearance(torch.from_numpy(q.reshape(1, -1, 2)), *obstacles)[0].numpy().reshape(40, 8)
        t = np.minimum(t + np.clip(sd, 0.0, None), 0.3)
    np.testing.assert_allclose(x, t, atol=1e-6)
    inside = clearance(torch.from_numpy(pts)[None], *obstacles)[0].numpy() <= 0
    assert (x[inside] == 0).all()


def test_rays_hit_a_disc_and_a_rotated_box_by_hand():
    disc = _scene([[0.5, 0.5, 0.1, 0.1, 0.0]], [DISC])
    np.testing.assert_allclose(range_readings(np.array([[0.2, 0.5]]), disc, 4, 1.0)[0], [0.2, 1.0, 1.0, 1.0],
                               atol=1e-12)
    diamond = _scene([[0.5, 0.5, 0.1, 0.1, math.pi / 4]], [BOX])  # a square turned 45 degrees
    got = range_readings(np.array([[0.1, 0.5]]), diamond, 4, 1.0)[0]
    np.testing.assert_allclose(got, [0.4 - 0.1 * math.sqrt(2), 1.0, 1.0, 1.0], atol=1e-12)


def test_generated_sensors_are_capped_and_not_the_clearance():
    s = prm2d_clearance(np.random.default_rng(1), num_nodes=60, num_rays=6, max_range=0.2)
    assert s.x.shape == (60, 6) and (s.x <= 0.2).all() and (s.x == 0.2).any() and (s.x < 0.2).any()
    scene = Scene.from_extra(s.extra)
    clr = clearance(torch.from_numpy(s.pos)[None], *(torch.from_numpy(v)[None] for v in
                                                    (scene.params, scene.kind, scene.mask)))[0].numpy()
    assert (s.x.min(1) >= np.minimum(clr, 0.2) - 1e-9).all()  # a ray never sees closer than the clearance


@pytest.mark.parametrize("params, match", [
    ({"weight": -1.0}, "weight"),
    ({"scale": 0.0}, "scale"),
    ({"cost_resolution": 0.0}, "cost_resolution"),
    ({"num_rays": 0}, "num_rays"),
    ({"max_range": 0.0}, "max_range"),
    ({"num_nodes": 1}, "num_nodes"),
])
def test_refuses_bad_parameters(params, match):
    with pytest.raises(ValueError, match=match):
        prm2d_clearance(np.random.default_rng(0), **{"num_nodes": 30, **params})


def test_the_robot_radius_is_taken_off_the_clearance_and_unknown_parameters_are_refused():
    wall = _scene([[0.5, 0.0, 0.6, 0.02, 0.0]], [BOX])
    c = clearance_cost(np.array([[0.1, 0.07], [0.9, 0.07]]), np.array([[0, 1]]), wall, 1.0, 0.1, robot_radius=0.03)
    assert c[0] == pytest.approx(0.8 * (1 + math.exp(-0.02 / 0.1)), rel=1e-12)
    s = prm2d_clearance(np.random.default_rng(0), num_nodes=30, robot_radius=0.02)
    assert float(s.extra["robot_radius"][0]) == 0.02
    with pytest.raises(TypeError, match="nope"):
        prm2d_clearance(np.random.default_rng(0), num_nodes=30, nope=1)
