"""Baxter domain speed: collision checks per second (FCL and torch) and PRM* build times vs OMPL.

    python benchmarks/baxter.py [--quick] [--device cuda] [--skip-ompl | --ompl-sizes 300] [--threads 1 2]
                                [--repeats 3]

OMPL's PRM* is timed once per roadmap size in ``--ompl-sizes`` (default both; PRM*-1200 took 952 s on one
loaded core, docs/benchmarks.md).

Every number is the median over ``--repeats`` runs, for each torch thread count in ``--threads``; the
load average is printed first (the machine may be shared).
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import torch


def _median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer configurations, fewer repeats")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--skip-ompl", action="store_true")
    ap.add_argument("--ompl-sizes", type=int, nargs="+", default=[300, 1200], help="roadmap sizes OMPL builds")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--repeats", type=int, default=None)
    args = ap.parse_args()
    from torchrl_grmpn.domains.baxter import FCLChecker, TorchChecker, batched_prm, ompl_prm_star, random_scene

    reps = args.repeats or (3 if args.quick else 5)
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}, device: {args.device}", flush=True)
    scene = random_scene(np.random.default_rng(0))
    t = time.perf_counter()
    fcl = FCLChecker(scene)
    tch = TorchChecker(scene, arm=fcl.arm if args.device == "cpu" else None, device=args.device)
    print(f"checker set-up (incl. body fields, once per process): {time.perf_counter() - t:.2f} s")
    print(f"scene change (torch broad-phase grid): {_median_time(lambda: tch.set_scene(scene), reps) * 1e3:.1f} ms")
    rng = np.random.default_rng(1)
    n_fcl, n_t = (2000, 20000) if args.quick else (10000, 200000)
    qf = fcl.arm.sample(n_fcl, rng)
    qt = torch.as_tensor(fcl.arm.sample(n_t, rng), dtype=torch.float32, device=args.device)
    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)
    print(f"FCL checks/s: {n_fcl / _median_time(lambda: fcl.check(qf), reps):,.0f}", flush=True)
    sizes = (300, 1200)
    omp = {}
    for th in args.threads:
        torch.set_num_threads(th)
        tch.check(qt[:1000])  # warm-up
        rate = n_t / _median_time(lambda: (tch.check(qt), sync()), reps)
        print(f"[{th} thread(s)] torch checks/s: {rate:,.0f}", flush=True)
        for n in sizes:
            def build():
                batched_prm(tch, n, np.random.default_rng(0))
                sync()

            ours = _median_time(build, reps if n == 300 or not args.quick else 1)
            _, e, _ = batched_prm(tch, n, np.random.default_rng(0))
            line = f"[{th} thread(s)] PRM*-{n}: ours {ours:.2f} s ({len(e) // 2} edges)"
            if not args.skip_ompl and n in args.ompl_sizes:
                if n not in omp:
                    t = time.perf_counter()
                    _, e2, _ = ompl_prm_star(scene, n, seed=0, checker=fcl)
                    omp[n] = (time.perf_counter() - t, len(e2) // 2)
                line += f", OMPL PRM* + FCL {omp[n][0]:.2f} s ({omp[n][1]} edges), speed-up {omp[n][0] / ours:.1f}x"
            print(line, flush=True)
    print(f"load average: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
