"""Wall-clock timing shared by the benchmark scripts (a helper module: ``make bench`` does not run it)."""
from __future__ import annotations

import time
from typing import Callable

import torch


def timeit(fn: Callable[[], object], warmup: int, repeat: int, device: str) -> list[float]:
    """Seconds of each of ``repeat`` calls of ``fn`` after ``warmup`` untimed ones (CUDA synchronised)."""
    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)
    for _ in range(warmup):
        fn()
    sync()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        sync()
        times.append(time.perf_counter() - t)
    return times
