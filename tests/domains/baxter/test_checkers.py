import numpy as np
import pytest

from torchrl_grmpn.domains.baxter.fcl_checker import FCLChecker
from torchrl_grmpn.domains.baxter.scene import random_scene
from torchrl_grmpn.domains.baxter.torch_checker import TorchChecker


def test_torch_checker_never_frees_an_fcl_collision():
    """10k configurations over two scenes: every FCL collision is also a torch collision."""
    total = 0
    for seed in (0, 1):
        scene = random_scene(np.random.default_rng(seed))
        fcl_chk = FCLChecker(scene)
        torch_chk = TorchChecker(scene, arm=fcl_chk.arm)
        q = fcl_chk.arm.sample(5000, np.random.default_rng(100 + seed))
        f = fcl_chk.check(q)
        t = torch_chk.check(q).numpy()
        assert not (f & ~t).any(), f"{int((f & ~t).sum())} FCL collisions called free"
        assert 0.05 < f.mean() < 0.95  # the test exercises both outcomes
        assert t.mean() - f.mean() < 0.15  # and the torch checker is not uselessly conservative
        total += len(q)
    assert total >= 10_000


def test_fcl_sees_obstacles_and_self():
    scene = random_scene(np.random.default_rng(0))
    q = FCLChecker(None).arm.sample(1000, np.random.default_rng(5))
    with_obs = FCLChecker(scene, self_collision=False).check(q)
    self_only = FCLChecker(None).check(q)
    assert with_obs.any() and self_only.any()
    assert not FCLChecker(None, self_collision=False).check(q).any()  # nothing to hit


def test_scene_seed_reproduces():
    a, b = random_scene(np.random.default_rng(7)), random_scene(np.random.default_rng(7))
    for k, v in a.to_extra().items():
        assert np.array_equal(v, b.to_extra()[k])
    with pytest.raises(ValueError, match="n_tables"):
        random_scene(np.random.default_rng(0), n_tables=3)
