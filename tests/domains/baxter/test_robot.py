import numpy as np
import pytest
import torch

from torchrl_grmpn.domains.baxter.robot import BaxterArm


@pytest.fixture(scope="module")
def arm():
    return BaxterArm()


def test_fk_agrees_with_yourdfpy(arm):
    q = arm.sample(6, np.random.default_rng(3))
    T_np = arm.fk_numpy(q)
    T_t = arm.fk(torch.from_numpy(q).float()).double().numpy()
    T_pk = arm.fk_pk(torch.from_numpy(q).float()).double().numpy()
    for b in range(len(q)):
        arm.urdf.update_cfg(dict(zip(arm.joint_names, q[b])))
        ref = np.stack([arm.urdf.get_transform(f, "base") for f in arm.frames])
        assert np.abs(T_np[b] - ref).max() < 1e-6  # pk stores offsets in float32
        assert np.abs(T_t[b] - ref).max() < 1e-5
        assert np.abs(T_pk[b] - ref).max() < 1e-5


def test_model_matches_urdf(arm):
    assert arm.joint_names == ["right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2"]
    links = {g.link for g in arm.arm_geoms}
    assert {"right_upper_elbow_visual", "right_upper_forearm_visual", "r_gripper_l_finger"} <= links
    assert {"torso", "pedestal"} <= {g.link for g in arm.body_geoms if g.kind == "mesh"}
    assert (arm.lower < arm.upper).all()


def test_bad_input(arm):
    with pytest.raises(ValueError, match="q must have shape"):
        arm.fk(torch.zeros(3, 6))
    with pytest.raises(TypeError):
        arm.fk(np.zeros((3, 7)))
