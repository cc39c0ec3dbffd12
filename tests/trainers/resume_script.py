"""Train a tiny GrMPN deterministically; SIGKILL itself during epoch ``--kill-at`` (for the resume test).

``--recipe gat``: GrMPN-GAT with the defaults; ``--recipe gn_q_range``: GrMPN-GN with the residual update,
max aggregation and the Q readout, trained with k drawn from 2..5 for each minibatch (torch's global RNG)."""
import argparse
import json
import os
import signal
import sys

import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
from tests.helpers import maze_batch  # noqa: E402

import torchrl_grmpn as tg  # noqa: E402
from torchrl_grmpn.objectives import GrMPNImitationLoss  # noqa: E402
from torchrl_grmpn.trainers import ImitationTrainer  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--ckpt", required=True)
    p.add_argument("--kill-at", type=int, default=0)
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--recipe", choices=("gat", "gn_q_range"), default="gat")
    a = p.parse_args()
    torch.set_num_threads(1)
    gb = maze_batch(14, size=5, seed=1)
    torch.manual_seed(0)
    if a.recipe == "gat":
        net = tg.modules.GrMPN(variant="gat", hidden=8, steps=4)
        loss = GrMPNImitationLoss(net, nodes="demo")
    else:
        net = tg.modules.GrMPN(variant="gn", hidden=8, steps=4, state_update="residual", aggregate="max", readout="q")
        loss = GrMPNImitationLoss(net, nodes="demo", train_steps=(2, 5))
    tr = ImitationTrainer(
        loss, gb[:10], gb[10:], epochs=a.epochs, batch_size=3, lr=3e-3,
        lr_schedule="cosine", logger="csv", log_dir=os.path.join(a.ckpt, "logs"), checkpoint_dir=a.ckpt,
        seed=3, deterministic=True, progress_bar=False,
    )
    if a.kill_at:
        def killer():
            if tr.epoch == a.kill_at:
                os.kill(os.getpid(), signal.SIGKILL)
        tr.register_op("post_steps", killer)  # runs mid-epoch-boundary, before that epoch's checkpoint
    tr.resume()
    start = tr.epoch
    tr.train()
    flat = torch.cat([p.detach().reshape(-1) for p in net.parameters()])
    print(json.dumps({"val": tr.validation.last, "best": tr.validation.best, "epoch": tr.epoch, "start": start,
                      "params": flat.tolist(), "earlier_s": tr.clock.earlier_s, "complete": tr.clock.complete}))
