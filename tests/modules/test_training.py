"""A few hundred seeded imitation steps on small random graphs beat a random policy on Acc."""
from __future__ import annotations

import pytest
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.graphs import keys as K

from tests.helpers import fit

from .conftest import random_batch


def accuracy(logits, gb):
    """Fraction of labelled nodes whose argmax slot is optimal, and the same for a uniform random policy."""
    act = gb.get(K.EXPERT_ACTION)
    valid = (act >= 0) & gb.get(K.NODE_MASK)
    opt = gb.get(K.EXPERT_OPTIMAL)
    pred = logits.argmax(-1)
    acc = opt.gather(-1, pred.unsqueeze(-1)).squeeze(-1)[valid].float().mean()
    rand = (opt.sum(-1).float() / gb.get(K.NBR_MASK).sum(-1).clamp(min=1).float())[valid].mean()
    return float(acc), float(rand)


def deep_supervised_ce(step_logits, gb):
    act = gb.get(K.EXPERT_ACTION)
    valid = act >= 0
    B, k, N, Kk = step_logits.shape
    logp = torch.log_softmax(step_logits, -1)
    chosen = logp.gather(-1, act.clamp(min=0).view(B, 1, N, 1).expand(B, k, N, 1)).squeeze(-1)
    return -(chosen * valid.unsqueeze(1)).sum() / (valid.sum() * k)


@pytest.mark.parametrize("variant", ["gat", "gn"])
def test_grmpn_learns_to_plan(variant, one_thread):
    torch.manual_seed(0)
    train, test = random_batch(1, 48, n=10), random_batch(2, 32, n=14)
    net = tg.modules.GrMPN(variant=variant, hidden=16, steps=6, heads=2)
    opt = torch.optim.Adam(net.parameters(), lr=3e-3)
    g = torch.Generator().manual_seed(0)
    for _ in range(150):
        idx = torch.randint(0, 48, (12,), generator=g)
        gb = train[idx]
        loss = deep_supervised_ce(net(gb.clone())["step_logits"], gb)
        opt.zero_grad()
        loss.backward()
        opt.step()
    with torch.no_grad():
        acc, rand = accuracy(net(test.clone(), steps=10)["logits"], test)
    assert acc > rand + 0.3, (acc, rand)


def test_scale_recipe_does_not_lose_accuracy_between_k_and_4k_steps_on_a_graph_4x_larger(one_thread):
    """The generalist's recipe in small: trained on 5x5 mazes over a range of steps with horizon-masked
    deep supervision, planning anytime on 10x10 mazes (4x the nodes) at k and 4k steps."""
    from torchrl_grmpn.objectives import GrMPNImitationLoss
    from torchrl_grmpn.trainers.generalist import mixed_batch

    torch.manual_seed(0)
    train = mixed_batch([("maze", {"size": 5}, 64)], seed=0)
    test = mixed_batch([("maze", {"size": 10}, 16)], seed=1)
    net = tg.modules.GrMPN(variant="gat", hidden=16, steps=6, heads=2, node_inputs="direction",
                           length_scale="edge", state_update="residual")
    fit(GrMPNImitationLoss(net, nodes="all", train_steps=(4, 8), horizon_mask=True), train, 120, 16)
    ecc = tg.modules.steps.hop_eccentricity(test.get(K.NBR), test.get(K.NBR_MASK), test.get(K.NODE_MASK),
                                            test.get(K.GOAL))
    net.eval()
    at = {k: tg.metrics.evaluate(net, test, threshold=3.0, steps=k, anytime=True) for k in (ecc, 4 * ecc)}
    _, rand = accuracy(torch.zeros(test.get(K.NBR).shape).masked_fill(~test.get(K.NBR_MASK), float("-inf")), test)
    assert at[ecc]["acc"] > rand + 0.2, (at[ecc]["acc"], rand)  # it learned to plan ...
    assert at[4 * ecc]["acc"] >= at[ecc]["acc"] - 0.01  # ... and more steps do not undo it
    assert at[4 * ecc]["succ"] >= at[ecc]["succ"]
