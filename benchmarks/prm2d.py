"""Benchmark: prm2d roadmap generation (batched torch PRM*) against OMPL's PRM* on the same scenes.

Generates ``--num`` roadmaps of ``--nodes`` milestones with the registered ``"prm2d"`` generator in a
pool of ``--workers`` processes (the dataset writer's path: one item per call, one torch thread per
worker, item ``i`` seeded with ``numpy.random.default_rng([seed, i])``), then runs the first
``--ompl`` of the same scenes through OMPL PRM* (``planner="ompl"``) in the same pool, scales its time
to ``--num`` roadmaps and prints the ratio.

    python benchmarks/prm2d.py            # 2000 x 200 nodes, 40 OMPL roadmaps (target <= 60 s on 2 cores)
    python benchmarks/prm2d.py --quick    # 200 x 200 nodes, 10 OMPL roadmaps
    python benchmarks/prm2d.py --connection forest --ompl 0   # LaValle's basic PRM (forest roadmaps)
"""
from __future__ import annotations

import argparse
import multiprocessing as mp
import time

import numpy as np


def _one(args):
    planner, nodes, seed, i, connection = args
    from torchrl_grmpn.domains.prm2d import prm2d

    s = prm2d(np.random.default_rng([seed, i]), num_nodes=nodes, planner=planner, connection=connection)
    return len(s.edges)


def _warm(_):
    import torchrl_grmpn.domains.prm2d  # noqa: F401  (import cost is not generation time)

    return 0


def _run(pool, planner, nodes, seed, count, connection="all"):
    t = time.perf_counter()
    edges = pool.map(_one, [(planner, nodes, seed, i, connection) for i in range(count)], chunksize=4)
    return time.perf_counter() - t, float(np.mean(edges))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--num", type=int, default=2000)
    ap.add_argument("--nodes", type=int, default=200)
    ap.add_argument("--ompl", type=int, default=40, help="scenes also run through OMPL PRM*")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--connection", choices=("all", "forest"), default="all",
                    help="our roadmaps: PRM* (all free edges) or LaValle's basic PRM (forest)")
    ap.add_argument("--quick", action="store_true", help="200 roadmaps, 10 through OMPL")
    args = ap.parse_args()
    if args.quick:
        args.num, args.ompl = 200, 10
    with mp.get_context("spawn").Pool(args.workers) as pool:
        pool.map(_warm, range(args.workers))
        ours, ours_edges = _run(pool, "batched", args.nodes, args.seed, args.num, args.connection)
        ref, ref_edges = _run(pool, "ompl", args.nodes, args.seed, args.ompl) if args.ompl else (0.0, 0.0)
    name = "PRM*" if args.connection == "all" else "basic PRM (forest)"
    print(f"prm2d batched torch {name}: {args.num} roadmaps x {args.nodes} nodes in {ours:.1f} s "
          f"({1e3 * ours / args.num:.1f} ms/roadmap wall, {args.workers} workers, {ours_edges / 2:.0f} edges)")
    if not args.ompl:
        return
    ref_scaled = ref * args.num / args.ompl
    print(f"OMPL PRM* same scenes:    {args.ompl} roadmaps in {ref:.1f} s "
          f"-> {ref_scaled:.1f} s scaled to {args.num} ({ref_edges / 2:.0f} edges)")
    print(f"ratio OMPL / ours: {ref_scaled / ours:.2f}x")


if __name__ == "__main__":
    main()
