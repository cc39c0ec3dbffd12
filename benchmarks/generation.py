"""Dataset generation and reading benchmarks (issue 4).

1. 5000 GPPN mazes of 16x16 with full expert labels and 7 demonstrations each (target <= 3 s, 2 workers).
2. 10000 irregular graphs of 100 nodes (dense preset, the heaviest; target <= 60 s, 2 workers).
3. Reading a 5000-maze 20x20 dataset batch by batch: peak RSS of the reading process vs dataset size.

Run: ``python benchmarks/generation.py [--quick] [--workers 2]``
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

_READER = """
import sys, torch, torchrl_grmpn as tg
def hwm():  # peak RSS of this process in KiB (VmHWM resets on exec, unlike ru_maxrss)
    return int(next(l for l in open("/proc/self/status") if l.startswith("VmHWM")).split()[1])
base = hwm()
ds = tg.data.load(sys.argv[1])
sp = ds.split("train")
nodes = 0
for b in sp.batches(256, shuffle=True):
    nodes += int(b["graph", "node_mask"].sum())
peak = hwm()
print(f"{base / 1024:.1f} {peak / 1024:.1f} {nodes}")
"""


def _size_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) / 2**20


def main() -> None:
    import torchrl_grmpn as tg
    import torchrl_grmpn.data  # noqa: F401  (import torchrl outside the timed regions)

    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="10x fewer graphs")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    scale = 10 if args.quick else 1
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        n = 5000 // scale
        t = time.perf_counter()
        tg.data.generate("maze", d / "maze16", num=n, size=16, num_demos=7, workers=args.workers, progress=False)
        dt = time.perf_counter() - t
        print(f"mazes 16x16: {n} with labels + 7 demos, {args.workers} workers: {dt:.2f} s (target <= 3 s for 5000)")

        n = 10000 // scale
        t = time.perf_counter()
        tg.data.generate("irregular", d / "irr", num=n, num_nodes=100, kind="dense", workers=args.workers, progress=False)
        dt = time.perf_counter() - t
        print(f"irregular dense 100 nodes: {n} graphs, {args.workers} workers: {dt:.2f} s (target <= 60 s for 10000)")

        n = 5000 // scale
        path = tg.data.generate("maze", d / "maze20", num=n, size=20, workers=args.workers, progress=False)
        out = subprocess.run([sys.executable, "-c", _READER, str(path)], capture_output=True, text=True, check=True)
        base, peak, nodes = out.stdout.split()
        print(
            f"reading {n} mazes 20x20 ({_size_mb(path):.0f} MiB on disk, {int(nodes)} nodes) in batches of 256: "
            f"peak RSS {float(peak):.0f} MiB (after imports {float(base):.0f} MiB)"
        )


if __name__ == "__main__":
    main()
