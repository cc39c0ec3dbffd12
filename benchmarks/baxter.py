"""Baxter domain speed: collision checks per second (FCL and torch) and PRM* build times vs OMPL.

    python benchmarks/baxter.py [--quick] [--device cuda] [--skip-ompl]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import torch


def _rate(fn, n: int) -> float:
    t = time.perf_counter()
    fn()
    return n / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="fewer configurations, PRM* sizes 300 only")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--skip-ompl", action="store_true")
    args = ap.parse_args()
    from torchrl_grmpn.domains.baxter import FCLChecker, TorchChecker, batched_prm, ompl_prm_star, random_scene

    scene = random_scene(np.random.default_rng(0))
    fcl = FCLChecker(scene)
    tch = TorchChecker(scene, device=args.device)
    rng = np.random.default_rng(1)
    n_fcl, n_t = (2000, 20000) if args.quick else (10000, 200000)
    qf = fcl.arm.sample(n_fcl, rng)
    qt = torch.as_tensor(fcl.arm.sample(n_t, rng), dtype=torch.float32, device=args.device)
    tch.check(qt[:1000])  # warm-up
    sync = torch.cuda.synchronize if args.device.startswith("cuda") else (lambda: None)
    print(f"torch threads: {torch.get_num_threads()}, device: {args.device}")
    print(f"FCL checks/s:   {_rate(lambda: fcl.check(qf), n_fcl):,.0f}")
    print(f"torch checks/s: {_rate(lambda: (tch.check(qt), sync()), n_t):,.0f}")
    sizes = (300,) if args.quick else (300, 1200)
    for n in sizes:
        t = time.perf_counter()
        _, e, _ = batched_prm(tch, n, np.random.default_rng(0))
        sync()
        ours = time.perf_counter() - t
        line = f"PRM*-{n}: ours {ours:.2f} s ({len(e) // 2} edges)"
        if not args.skip_ompl:
            t = time.perf_counter()
            _, e2, _ = ompl_prm_star(scene, n, seed=0, checker=fcl)
            omp = time.perf_counter() - t
            line += f", OMPL PRM* + FCL {omp:.2f} s ({len(e2) // 2} edges), speed-up {omp / ours:.1f}x"
        print(line, flush=True)


if __name__ == "__main__":
    main()
