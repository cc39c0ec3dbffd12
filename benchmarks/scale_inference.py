"""Planner inference against scipy's Dijkstra on the same roadmaps: full-history vs last-step-only forward.

Times a shipped planner (``--model``, default ``grmpn-gat-prm2d``) on PRM* roadmaps (``--nodes`` milestones)
at ``k`` steps (``--steps``, an int or ``auto``), with the
per-step stack kept (``history=True``, what training needs) and without (``history=False``, what
evaluation and planning use), and :func:`scipy.sparse.csgraph.dijkstra` from every goal on the same
batch; prints seconds and peak resident memory growth. ``python benchmarks/scale_inference.py --threads 2``;
``... --model grmpn-bf-general --steps auto`` times GrMPN-BF run to its fixed point.
"""
from __future__ import annotations

import argparse
import resource

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import dijkstra

import torchrl_grmpn as tg
from torchrl_grmpn.data.collate import collate
from torchrl_grmpn.domains.prm2d import prm2d
from torchrl_grmpn.graphs import keys as K

from _timing import timeit


def dijkstra_all(gb) -> None:
    nbr, mask, cost = gb.get(K.NBR), gb.get(K.NBR_MASK), gb.get(K.EDGE_COST)
    B, N, _ = nbr.shape
    b, i, k = mask.nonzero(as_tuple=True)
    rev = sp.csr_matrix((cost[b, i, k].double().numpy(), ((b * N + nbr[b, i, k]).numpy(), (b * N + i).numpy())),
                        shape=(B * N, B * N))
    dijkstra(rev, directed=True, indices=(torch.arange(B) * N + gb.get(K.GOAL)).numpy(), min_only=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--graphs", type=int, default=200)
    p.add_argument("--nodes", type=int, default=500)
    p.add_argument("--steps", type=lambda v: v if v == "auto" else int(v), default=40, help="an int or 'auto'")
    p.add_argument("--model", default="grmpn-gat-prm2d", help="a shipped checkpoint")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--chunk", type=int, default=32, help="roadmaps per forward pass (as evaluation batches them)")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    rng = np.random.default_rng(0)
    gb = collate([prm2d(rng, num_nodes=a.nodes) for _ in range(a.graphs)], label=False)
    net = tg.load_pretrained(a.model).eval()
    net.anytime = False  # the forward alone
    td = gb.exclude(K.EXPERT, "demo")
    print(f"{a.graphs} PRM* roadmaps of {a.nodes} nodes (K = {gb.get(K.NBR).shape[-1]} slots), k = {a.steps}, "
          f"{a.chunk} a forward pass, {a.threads} threads")
    rows = {}

    def forward(history: bool) -> None:
        with torch.no_grad():
            for lo in range(0, a.graphs, a.chunk):
                net(td[lo : lo + a.chunk].copy(), steps=a.steps, history=history)

    for history in (False, True):  # the last-step forward first: peak RSS only grows
        rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t = timeit(lambda: forward(history), 1, a.repeat, "cpu")
        rows[f"{a.model} history={history}"] = (min(t), resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0)
    t = timeit(lambda: dijkstra_all(gb), 1, a.repeat, "cpu")
    rows["scipy Dijkstra (all goals)"] = (min(t), 0)
    base = rows["scipy Dijkstra (all goals)"][0]
    for name, (s, rss) in rows.items():
        print(f"{name:32s} {s:8.3f} s  {s / base:7.1f}x Dijkstra  peak RSS growth +{rss / 1024:.0f} MiB")


if __name__ == "__main__":
    main()
