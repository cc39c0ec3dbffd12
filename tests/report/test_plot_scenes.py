"""``grmpn plot roadmap`` and ``grmpn plot arm`` draw the scenes stored in a dataset."""
import pytest

import torchrl_grmpn as tg
from torchrl_grmpn.cli.plot import main


def _png(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_plot_roadmap_with_a_planner(tmp_path):
    tg.data.generate("prm2d", str(tmp_path / "prm"), num=2, seed=0, num_nodes=40, progress=False)
    net = tg.modules.GrMPN(variant="gat", steps=3)
    from torchrl_grmpn.checkpoints import save_model

    save_model(tmp_path / "net.pt", net, {"_target_": "torchrl_grmpn.modules.GrMPN", "variant": "gat", "steps": 3})
    out = tmp_path / "roadmap.png"
    assert main(["roadmap", "--data", str(tmp_path / "prm"), "--split", "train", "--checkpoint",
                 str(tmp_path / "net.pt"), "--out", str(out)]) == 0
    _png(out)


@pytest.mark.slow
def test_plot_arm_motion(tmp_path):
    tg.data.generate("baxter", str(tmp_path / "bax"), num=1, seed=0, num_nodes=40, num_starts=2, progress=False)
    out = tmp_path / "arm.png"
    assert main(["arm", "--data", str(tmp_path / "bax"), "--split", "train", "--out", str(out)]) == 0
    _png(out)
