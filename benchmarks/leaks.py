"""No leaks under load: resident memory of long GraphPlanningEnv runs and repeated planner evaluations.

Two loads, each sampled every ``--every`` iterations for the process's resident set size (RSS):

* ``env``: ``--steps`` (10,000) steps of ``GraphPlanningEnv`` at batch ``--batch`` (1,024) on a bank of
  16 200-node irregular graphs (Sparse preset), random legal actions, and every 100 steps a partial
  reset (``"_reset"`` = the finished episodes, the others kept);
* ``eval``: ``--evals`` (1,000) calls of ``tg.metrics.evaluate`` of a GrMPN-GAT on a batch of the graphs.

After the warm-up (the first ``--warmup`` fraction of each run) the RSS must stay flat: it may not grow
by more than ``--tolerance-mib`` from the end of the warm-up to the end, nor trend upwards by more than
that over the run (least-squares slope times the run length). The script prints one JSON line per load
and exits 1 when either load fails the test.

Usage: ``python benchmarks/leaks.py [--quick] [--threads 1]``.
"""
from __future__ import annotations

import argparse
import gc
import json
import logging
import sys
import time

import numpy as np
import psutil
import torch

import torchrl_grmpn as tg

log = logging.getLogger("benchmarks.leaks")
MIB = 1 << 20


def _rss() -> float:
    gc.collect()
    return psutil.Process().memory_info().rss / MIB


def bank(num_graphs: int, num_nodes: int, seed: int = 0):
    """``num_graphs`` labelled irregular graphs (Sparse preset) of ``num_nodes`` nodes."""
    from torchrl_grmpn.domains import get_generator

    gen = get_generator("irregular")
    samples = [gen(np.random.default_rng(seed + i), num_nodes=num_nodes, kind="sparse") for i in range(num_graphs)]
    return tg.graphs.with_expert(tg.graphs.stack([
        tg.graphs.from_edge_list(s.edges, len(s.pos), goal=s.goal, cost=s.cost, pos=s.pos) for s in samples]))


def _summary(name: str, samples: list[tuple[int, float]], warmup: float, tolerance: float, seconds: float) -> dict:
    its = np.asarray([i for i, _ in samples], dtype=float)
    rss = np.asarray([r for _, r in samples])
    after = its >= warmup * its[-1]
    slope = float(np.polyfit(its[after], rss[after], 1)[0]) if after.sum() > 1 else 0.0
    span = its[after][-1] - its[after][0] if after.sum() > 1 else 0.0
    growth = float(rss[after][-1] - rss[after][0])
    out = {
        "load": name,
        "iterations": int(its[-1]),
        "seconds": round(seconds, 1),
        "rss_start_mib": round(float(rss[0]), 1),
        "rss_after_warmup_mib": round(float(rss[after][0]), 1),
        "rss_end_mib": round(float(rss[-1]), 1),
        "rss_max_after_warmup_mib": round(float(rss[after].max()), 1),
        "growth_after_warmup_mib": round(growth, 2),
        "trend_mib_per_1000": round(slope * 1000, 3),
        "trend_over_run_mib": round(slope * span, 2),
        "tolerance_mib": tolerance,
    }
    out["flat"] = bool(growth <= tolerance and slope * span <= tolerance)
    return out


def env_load(steps: int, batch: int, num_nodes: int, every: int, reset_every: int = 100, seed: int = 0):
    """Random legal actions; every ``reset_every`` steps a partial reset renews the finished episodes."""
    from torchrl_grmpn.envs import GraphPlanningEnv

    env = GraphPlanningEnv(bank(16, num_nodes, seed), batch_size=[batch], seed=seed)
    gen = torch.Generator().manual_seed(seed)
    td = env.reset()
    samples = [(0, _rss())]
    t = time.perf_counter()
    for i in range(1, steps + 1):
        mask = td.get("action_mask")
        weights = mask.float() + (~mask.any(-1, keepdim=True)).float()  # a stuck node: any slot (a no-op)
        td.set("action", torch.multinomial(weights, 1, generator=gen).squeeze(-1))
        td = env.step(td).get("next")
        if i % reset_every == 0:  # partial reset: the state is in td, only the done episodes start anew
            td.set("_reset", td.get("done").clone())
            td = env.reset(td)
        if i % every == 0:
            samples.append((i, _rss()))
    return samples, time.perf_counter() - t


def eval_load(evals: int, graphs: int, num_nodes: int, every: int, seed: int = 0) -> tuple[list, float]:
    gb = bank(graphs, num_nodes, seed + 1000)
    torch.manual_seed(seed)
    net = tg.modules.GrMPN(variant="gat", hidden=16, steps=10, heads=2).eval()
    samples = [(0, _rss())]
    t = time.perf_counter()
    for i in range(1, evals + 1):
        with torch.no_grad():
            m = tg.metrics.evaluate(net, gb, threshold=0.1)
        assert 0.0 <= m["acc"] <= 1.0
        if i % every == 0:
            samples.append((i, _rss()))
    return samples, time.perf_counter() - t


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=10_000)
    p.add_argument("--batch", type=int, default=1024)
    p.add_argument("--nodes", type=int, default=200)
    p.add_argument("--evals", type=int, default=1000)
    p.add_argument("--eval-graphs", type=int, default=4)
    p.add_argument("--every", type=int, default=0, help="sample the RSS every this many iterations (default 1/40 of a run)")
    p.add_argument("--warmup", type=float, default=0.2, help="fraction of each run that is warm-up")
    p.add_argument("--tolerance-mib", type=float, default=16.0)
    p.add_argument("--threads", type=int, default=0, help="torch intra-op threads (0: torch's default)")
    p.add_argument("--quick", action="store_true", help="1,000 env steps at batch 256, 100 evaluations")
    p.add_argument("--only", choices=["env", "eval"], default=None)
    a = p.parse_args(argv)
    if a.quick:
        a.steps, a.batch, a.evals = 1000, 256, 100
    if a.threads:
        torch.set_num_threads(a.threads)
    ok = True
    if a.only in (None, "env"):
        samples, secs = env_load(a.steps, a.batch, a.nodes, a.every or max(1, a.steps // 40))
        res = _summary("env", samples, a.warmup, a.tolerance_mib, secs)
        res.update(batch=a.batch, nodes=a.nodes, steps_per_s=round(a.steps / secs, 1))
        print(json.dumps(res))
        ok &= res["flat"]
    if a.only in (None, "eval"):
        samples, secs = eval_load(a.evals, a.eval_graphs, a.nodes, a.every or max(1, a.evals // 40))
        res = _summary("eval", samples, a.warmup, a.tolerance_mib, secs)
        res.update(graphs=a.eval_graphs, nodes=a.nodes, evals_per_s=round(a.evals / secs, 2))
        print(json.dumps(res))
        ok &= res["flat"]
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
