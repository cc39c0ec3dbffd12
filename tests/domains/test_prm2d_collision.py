"""The fast prm2d collision checks agree with python-fcl on the same geometry."""
import numpy as np
import pytest
import torch

fcl = pytest.importorskip("fcl")

from torchrl_grmpn.domains.prm2d import (  # noqa: E402
    DISC,
    clearance,
    points_in_collision,
    random_scene,
    segment_clearance,
    segments_in_collision,
)
from torchrl_grmpn.domains.prm2d.collision import as_obstacles, single_threaded  # noqa: E402


@pytest.fixture(autouse=True)
def _one_thread():
    with single_threaded():  # tiny ops: extra threads only spin on a shared machine
        yield

HEIGHT = 1.0  # obstacles are extruded prisms; the robot lives in the plane z = 0
BAND = 1e-6  # queries this close to an obstacle boundary are ambiguous under floating point


def _rot_z(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _fcl_obstacles(scene):
    objs = []
    for (cx, cy, hx, hy, th), kind, real in zip(scene.params, scene.kind, scene.mask):
        if not real:
            continue
        if kind == DISC:
            geom, rot = fcl.Cylinder(hx, HEIGHT), np.eye(3)
        else:
            geom, rot = fcl.Box(2 * hx, 2 * hy, HEIGHT), _rot_z(th)
        objs.append(fcl.CollisionObject(geom, fcl.Transform(rot, np.array([cx, cy, 0.0]))))
    manager = fcl.DynamicAABBTreeCollisionManager()
    manager.registerObjects(objs)
    manager.setup()
    return objs, manager


def _hits(robot, obstacles):
    data = fcl.CollisionData(request=fcl.CollisionRequest())
    obstacles[1].collide(robot, data, fcl.defaultCollisionCallback)
    return data.result.is_collision


def _capsule(a, b, r):
    d = np.array([b[0] - a[0], b[1] - a[1], 0.0])
    length = np.linalg.norm(d)
    u = d / length
    rot = np.stack([np.array([0.0, 0.0, 1.0]), np.array([u[1], -u[0], 0.0]), u], 1)
    if np.linalg.det(rot) < 0:
        rot[:, 1] *= -1
    mid = np.array([(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, 0.0])
    return fcl.CollisionObject(fcl.Capsule(r, length), fcl.Transform(rot, mid))


def _scenes(seed, count):
    rng = np.random.default_rng(seed)
    return rng, [random_scene(rng, min_obstacles=6, max_obstacles=12) for _ in range(count)]


@pytest.mark.parametrize("radius", [0.0, 0.03])
def test_points_agree_with_fcl(radius):
    rng, scenes = _scenes(0, 10)
    checked = 0
    for scene in scenes:
        obs = as_obstacles(scene.params, scene.kind, scene.mask)
        pts = rng.random((1000, 2))
        ours = points_in_collision(torch.from_numpy(pts)[None], *obs, radius)[0].numpy()
        clr = clearance(torch.from_numpy(pts)[None], *obs)[0].numpy()
        fobs = _fcl_obstacles(scene)
        for p, hit, c in zip(pts, ours, clr):
            if abs(c - radius) < BAND:
                continue
            sphere = fcl.CollisionObject(fcl.Sphere(max(radius, 1e-9)), fcl.Transform(np.array([p[0], p[1], 0.0])))
            assert hit == _hits(sphere, fobs), (p, c)
            checked += 1
    assert checked >= 9990


def test_clearance_matches_fcl_distance():
    rng, scenes = _scenes(1, 3)
    for scene in scenes:
        obs = as_obstacles(scene.params, scene.kind, scene.mask)
        pts = rng.random((100, 2))
        clr = clearance(torch.from_numpy(pts)[None], *obs)[0].numpy()
        fobs = _fcl_obstacles(scene)
        for p, c in zip(pts, clr):
            if c <= 1e-3:
                continue
            probe = fcl.CollisionObject(fcl.Sphere(1e-9), fcl.Transform(np.array([p[0], p[1], 0.0])))
            d = min(fcl.distance(probe, o, fcl.DistanceRequest(), fcl.DistanceResult()) for o in fobs[0])
            assert d == pytest.approx(c, abs=1e-5)


def test_segments_agree_with_fcl():
    rng, scenes = _scenes(2, 10)
    radius = 0.02
    checked = hits = 0
    for scene in scenes:
        obs = as_obstacles(scene.params, scene.kind, scene.mask)
        a = rng.random((1000, 2))
        ang = rng.uniform(0, 2 * np.pi, 1000)
        b = a + rng.uniform(0.01, 0.4, (1000, 1)) * np.stack([np.cos(ang), np.sin(ang)], 1)
        ta, tb = torch.from_numpy(a)[None], torch.from_numpy(b)[None]
        exact = segments_in_collision(ta, tb, *obs, radius, resolution=None)[0].numpy()
        sampled = segments_in_collision(ta, tb, *obs, radius, resolution=0.005)[0].numpy()
        clr = segment_clearance(ta, tb, *obs)[0].numpy()
        fobs = _fcl_obstacles(scene)
        for i in range(1000):
            if abs(clr[i] - radius) < BAND:
                continue
            truth = _hits(_capsule(a[i], b[i], radius), fobs)
            assert exact[i] == truth, (a[i], b[i], clr[i])
            # the fixed-resolution local planner never reports a false collision
            assert not sampled[i] or truth
            checked += 1
            hits += truth
        # and misses only grazing contacts: at most a few per thousand
        assert (exact & ~sampled).sum() <= 5
    assert checked >= 9990 and 1000 < hits < 9000


def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="params"):
        as_obstacles(np.zeros((3, 4)), np.zeros(3, dtype=np.int64), np.ones(3, dtype=bool))
    with pytest.raises(ValueError, match="robot_radius"):
        points_in_collision(torch.zeros(1, 1, 2, dtype=torch.float64), *as_obstacles(
            np.zeros((1, 5)), np.zeros(1, dtype=np.int64), np.ones(1, dtype=bool)), robot_radius=-1.0)
