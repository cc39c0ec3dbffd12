"""2-rank data-parallel training (gloo, CPU) gives the parameters of 1-rank training on the same global batch."""
import pytest
import torch
import torch.multiprocessing as mp

from tests.trainers.ddp_worker import _spawned, train_params


@pytest.mark.slow
def test_two_ranks_match_one_rank(tmp_path):
    mp.spawn(_spawned, args=(2, str(tmp_path)), nprocs=2, join=True)
    two = torch.load(tmp_path / "params_w2.pt", weights_only=True)
    one = train_params(0, 1, str(tmp_path))
    assert two.shape == one.shape
    assert not torch.equal(one, torch.cat([p.reshape(-1) for p in _initial()]))  # training moved the weights
    torch.testing.assert_close(two, one, rtol=1e-5, atol=1e-6)


def _initial():
    import torchrl_grmpn as tg

    torch.manual_seed(0)
    return [p.detach() for p in tg.modules.GrMPN(variant="gat", hidden=8, steps=3).parameters()]
