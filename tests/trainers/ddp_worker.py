"""Data-parallel training of a tiny GrMPN: the function each rank runs (for the DDP test)."""
import os

import torch


def train_params(rank: int, world_size: int, out_dir: str, epochs: int = 2, batch_size: int = 4) -> torch.Tensor:
    """Train on 12 tiny mazes with ``world_size`` ranks; rank 0 returns (and writes) the final parameters."""
    import torch.distributed as dist

    from tests.helpers import maze_batch
    import torchrl_grmpn as tg
    from torchrl_grmpn.objectives import GrMPNImitationLoss
    from torchrl_grmpn.trainers import ImitationTrainer

    torch.set_num_threads(1)
    if world_size > 1:
        dist.init_process_group("gloo", init_method=f"file://{out_dir}/store", rank=rank, world_size=world_size)
    try:
        gb = maze_batch(12, size=5, seed=7)
        torch.manual_seed(0)
        net = tg.modules.GrMPN(variant="gat", hidden=8, steps=3)
        loss = GrMPNImitationLoss(net, nodes="demo")
        # SGD: RMSProp/Adam divide by the gradient's running RMS, which turns float noise in directions whose
        # exact gradient is zero (the value decoder's output bias: a softmax over neighbour values ignores a
        # constant) into lr-sized steps, so 1 and 2 ranks differ there by rounding, not by the algorithm.
        opt = torch.optim.SGD(loss.parameters(), lr=0.5, momentum=0.9)
        tr = ImitationTrainer(loss, gb, None, epochs=epochs, batch_size=batch_size, optimizer=opt,
                              clip_norm=1.0, logger="none", progress_bar=False, seed=5)
        tr.train()
        flat = torch.cat([p.detach().reshape(-1) for p in net.parameters()])
        if rank == 0:
            torch.save(flat, os.path.join(out_dir, f"params_w{world_size}.pt"))
        return flat
    finally:
        if world_size > 1:
            dist.destroy_process_group()


def _spawned(rank: int, world_size: int, out_dir: str) -> None:
    train_params(rank, world_size, out_dir)
