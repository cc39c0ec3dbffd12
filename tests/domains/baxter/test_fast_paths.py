"""The speed-ups must not change answers: broad phases agree with brute force, edges check every state once."""
import fcl
import numpy as np
import torch

from torchrl_grmpn.domains.baxter.distance_grid import DistanceGrid
from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.geometry import obstacle_sq_excess
from torchrl_grmpn.domains.baxter.prm import _validate_edges
from torchrl_grmpn.domains.baxter.scene import random_scene
from torchrl_grmpn.domains.baxter.torch_checker import TorchChecker


def _box_dist(x, c, h):
    return torch.linalg.vector_norm(((x - c).abs() - h).clamp_min(0), dim=-1)


def test_distance_grid_is_a_lower_bound_inside_and_outside():
    c, h = torch.tensor([0.1, -0.2, 0.3]), torch.tensor([0.2, 0.1, 0.3])
    grid = DistanceGrid.build(lambda x: _box_dist(x, c, h)[:, None], c - h - 0.1, c + h + 0.1, 0.03)
    p = torch.rand(20000, 3) * 3 - 1.5  # mostly outside the grid box
    exact = _box_dist(p, c, h)
    lb = grid.lower_bound(p.t()[None], torch.zeros(len(p), dtype=torch.long))[0]
    assert (lb <= exact + 1e-6).all()
    inside = ((p - c).abs() <= h + 0.1).all(-1)
    assert (exact - lb)[inside].max() <= 0.03 * 3**0.5 + 1e-3  # loose by at most twice the node offset


def test_torch_obstacle_broad_phase_equals_exact_sphere_test():
    scene = random_scene(np.random.default_rng(3))
    chk = TorchChecker(scene, self_collision=False)
    q = torch.as_tensor(chk.arm.sample(3000, np.random.default_rng(0)), dtype=torch.float32)
    p = chk.sphere_centres(q)  # [B, S, 3]
    sq = obstacle_sq_excess(p.reshape(-1, 3), *chk._obs_args).view(len(q), chk.num_spheres, -1)
    ref = (sq < chk._sph_r2[None, :, None]).flatten(1).any(1)
    got = chk.check(q)
    assert ref.any() and torch.equal(got, ref)


class _Ball:
    """A fake checker: joint-space ball obstacle, records every state it is asked about."""

    def __init__(self, centre, radius):
        self.centre, self.radius, self.seen = centre, radius, []

    def check(self, q):
        self.seen.append(q.clone())
        return torch.linalg.vector_norm(q - self.centre, dim=-1) < self.radius


def test_edges_checked_coarse_to_fine_each_state_once():
    rng = np.random.default_rng(0)
    pos = torch.as_tensor(rng.uniform(-1, 1, (40, 7)))
    pairs = torch.combinations(torch.arange(40), 2)[:300]
    jr, res = torch.full((7,), 2.0), 0.01
    n = ((pos[pairs[:, 1]] - pos[pairs[:, 0]]).abs() / (res * jr)).amax(-1).ceil().long()
    free = _Ball(torch.full((7,), 5.0), 0.1)  # hits nothing
    assert _validate_edges(free, pos, pairs, res, jr).all()
    assert sum(len(s) for s in free.seen) == int((n - 1).sum())  # every interior state exactly once
    ball = _Ball(torch.zeros(7, dtype=torch.float64), 0.9)
    got = _validate_edges(ball, pos, pairs, res, jr)
    ref = []
    for (i, j), k in zip(pairs.tolist(), n.tolist()):
        t = torch.arange(1, k, dtype=torch.float64)[:, None] / k
        ref.append(not ball.check(pos[i] + t * (pos[j] - pos[i])).any())
    assert got.tolist() == ref and 0 < sum(ref) < len(ref)


def test_fcl_broad_phase_equals_brute_force():
    scene = random_scene(np.random.default_rng(6))
    chk = FCLChecker(scene)
    q = chk.arm.sample(150, np.random.default_rng(2))
    poses = chk.arm.geom_poses_numpy(q)
    req = fcl.CollisionRequest()
    ref = np.zeros(len(q), dtype=bool)
    for b in range(len(q)):
        for o, T in zip(chk._arm_objs, poses[b]):
            o.setTransform(fcl.Transform(T[:3, :3], T[:3, 3]))
        pairs = [(a, o) for a in chk._arm_objs for o in chk._obs_objs]
        pairs += [(chk._arm_objs[i], chk._body_objs[j]) for i, j in chk.arm.arm_body_pairs]
        pairs += [(chk._arm_objs[i], chk._arm_objs[j]) for i, j in chk.arm.arm_arm_pairs]
        ref[b] = any(fcl.collide(x, y, req, fcl.CollisionResult()) for x, y in pairs)
    assert ref.any() and (~ref).any()
    assert np.array_equal(chk.check(q), ref)
