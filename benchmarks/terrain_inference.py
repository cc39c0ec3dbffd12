"""Planning one large terrain with GrMPN-BF at ``steps="auto"`` against scipy's Dijkstra on the same graph.

Builds one ``--size`` x ``--size`` procedural terrain (:func:`torchrl_grmpn.domains.terrain.from_elevation`), plans on
it with ``--model`` (default ``grmpn-bf-terrain``) run to its fixed point, once solved at once (no gradient,
last step only: Dijkstra on the learned costs, what evaluation and planning use) and once iterated (one Bellman
sweep over every edge per step), and times :func:`scipy.sparse.csgraph.dijkstra` from the goal on the same graph
(its CSR built from the batch, as the expert does). Prints seconds and the ratios.
``python benchmarks/terrain_inference.py --threads 1 --size 256``.
"""
from __future__ import annotations

import argparse

import numpy as np
import torch

import torchrl_grmpn as tg
from torchrl_grmpn.domains.terrain import from_elevation, value_noise
from torchrl_grmpn.graphs import keys as K

from _timing import timeit
from scale_inference import dijkstra_all


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--model", default="grmpn-bf-terrain")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--iterate", action="store_true", help="also time the iteration (slow on large maps)")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    rng = np.random.default_rng(0)
    z = 100.0 * (value_noise(rng, (a.size, a.size), 16.0, 4, 0.5) + 1.0) / 2.0
    g = from_elevation(z, cell_size=10.0, goal=(a.size // 2, a.size // 2))
    planner_input = g.exclude(K.EXPERT, "demo")
    net = tg.load_pretrained(a.model).eval()

    def solve() -> None:
        with torch.no_grad():
            net(planner_input.clone(), steps="auto", history=False)

    def iterate() -> None:
        with torch.no_grad():
            net(planner_input.clone(), steps="auto", history=True)

    t_solve = min(timeit(solve, 1, a.repeat, "cpu"))
    steps = net.last_steps
    t_dijkstra = min(timeit(lambda: dijkstra_all(g), 1, a.repeat, "cpu"))
    n = int(g.get(K.NODE_MASK).sum())
    print(f"{a.size}x{a.size} terrain ({n} nodes, {int(g.get(K.NBR_MASK).sum())} edges), {a.threads} thread(s)")
    print(f"{a.model}, steps='auto', solved : {t_solve:.3f} s ({steps} steps' worth)  = {t_solve / t_dijkstra:.1f}x Dijkstra")
    if a.iterate:
        t_iter = min(timeit(iterate, 0, 1, "cpu"))
        print(f"{a.model}, steps='auto', iterated: {t_iter:.3f} s ({net.last_steps} steps)  = {t_iter / t_dijkstra:.1f}x Dijkstra")
    print(f"scipy Dijkstra from the goal       : {t_dijkstra:.4f} s")


if __name__ == "__main__":
    main()
