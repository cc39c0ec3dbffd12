"""GPPN training cost: one minibatch (forward + backward) of Table 1's GPPN on 16x16 and 20x20 mazes.

The preset's model (150 LSTM channels, 7x7 recurrent kernel, k = 40) on 32 random mazes per minibatch,
the preset's batch size; the loss is the sum of every step's logits, whose backward pass costs what the imitation loss's does. Prints the
median time of a minibatch and what it implies for one epoch of 5000 training mazes (157 minibatches),
the row that takes longest to reproduce.

Usage: ``python benchmarks/gppn.py [--quick] [--device cuda] [--threads N] [--sizes 16 20]``
"""
from __future__ import annotations

import argparse
import math
import statistics

import torch

from _timing import timeit
from torchrl_grmpn.modules.gppn import GPPNCore


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats")
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--sizes", type=int, nargs="+", default=[16, 20])
    p.add_argument("--batch", type=int, default=32)
    p.add_argument("--steps", type=int, default=40)
    p.add_argument("--train-mazes", type=int, default=5000)
    a = p.parse_args(argv)
    if a.threads:
        torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    core = GPPNCore(steps=a.steps, l_h=150, kernel=7).to(a.device)
    warmup, repeat = (1, 3) if a.quick else (2, 10)
    batches = math.ceil(a.train_mazes / a.batch)
    print(f"GPPN l_h 150, kernel 7, k {a.steps}, {a.batch} mazes a minibatch, device {a.device}, "
          f"threads {torch.get_num_threads()}")
    for size in a.sizes:
        x = (torch.rand(a.batch, 2, size, size, device=a.device) > 0.5).float()

        def step():
            core.zero_grad(set_to_none=True)
            q, _ = core._image_plan(x, a.steps)
            q.sum().backward()

        t = statistics.median(timeit(step, warmup, repeat, a.device))
        print(f"{size}x{size}: {t * 1e3:9.1f} ms a minibatch (median of {repeat}); "
              f"{batches} minibatches ({a.train_mazes} mazes) = {t * batches / 60:.1f} min an epoch")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
