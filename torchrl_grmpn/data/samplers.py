r"""TorchRL samplers over a graph dataset: by graph, by demonstration, and size buckets.

* :class:`GraphSampler` — every graph equally likely (with or without replacement).
* :class:`DemoSampler` — every demonstration trajectory equally likely: a graph with :math:`S_b`
  demonstrations is drawn with probability :math:`S_b / \sum_{b'} S_{b'}`, and the drawn trajectory's
  slot goes into the sample as ``("demo", "index")`` (its start is ``("demo","start")[slot]``).
* :class:`BucketSampler` — every batch comes from one size bucket (:func:`size_buckets`), so that a
  trimmed batch pads at most 1.5x.

Examples:
    >>> import tempfile, torchrl_grmpn as tg
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = tg.data.generate("maze", f"{d}/m", num=6, size=8, progress=False)
    ...     rb = tg.data.replay_buffer(path, batch_size=4, sampler="demo")
    ...     s = rb.sample()
    ...     s.batch_size, bool((s["demo", "index"] >= 0).all())
    (torch.Size([4]), True)
"""
from __future__ import annotations

from typing import Any

import torch
from torchrl.data.replay_buffers.samplers import RandomSampler, Sampler, SamplerWithoutReplacement

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.data.collate import DEMO_START

__all__ = ["size_buckets", "GraphSampler", "DemoSampler", "BucketSampler", "DEMO_INDEX"]

#: the demonstration slot drawn by :class:`DemoSampler` ``[B]`` (long)
DEMO_INDEX = ("demo", "index")


def size_buckets(num_nodes: torch.Tensor, ratio: float = 1.5) -> list[torch.Tensor]:
    """Group graph indices so that in each group ``max(n) <= ratio * min(n)`` (so waste <= ratio).

    Examples:
        >>> [b.tolist() for b in size_buckets(torch.tensor([10, 100, 12, 140, 14, 16]))]
        [[0, 2, 4], [5], [1, 3]]
    """
    if ratio < 1.0:
        raise ValueError(f"ratio must be >= 1, got {ratio}")
    n = torch.as_tensor(num_nodes).reshape(-1)
    order = torch.argsort(n, stable=True)
    ns = n[order].tolist()
    buckets, start = [], 0
    for i in range(1, len(ns) + 1):
        if i == len(ns) or ns[i] > ratio * max(ns[start], 1):
            buckets.append(order[start:i].sort().values)
            start = i
    return buckets


def _storage_td(storage):
    return storage._storage if hasattr(storage, "_storage") else storage


class _Stateless(Sampler):
    def _empty(self) -> None:
        pass

    def dumps(self, path) -> None:
        pass

    def loads(self, path) -> None:
        pass

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        pass


def GraphSampler(replacement: bool = True, drop_last: bool = False) -> Sampler:
    """Uniform over graphs: torchrl's :class:`RandomSampler` or :class:`SamplerWithoutReplacement`."""
    return RandomSampler() if replacement else SamplerWithoutReplacement(drop_last=drop_last)


class DemoSampler(_Stateless):
    """Uniform over demonstration trajectories (module docstring); writes ``("demo","index")``."""

    requires_shared_state = False

    def __init__(self) -> None:
        self._cache: tuple[int, torch.Tensor, torch.Tensor] | None = None

    def _pairs(self, storage) -> tuple[torch.Tensor, torch.Tensor]:
        td = _storage_td(storage)
        key = (id(td), len(storage))
        if self._cache is None or self._cache[0] != key:
            starts = td.get(DEMO_START)[: len(storage)]
            b, s = (starts >= 0).nonzero(as_tuple=True)
            if not len(b):
                raise RuntimeError("DemoSampler: the storage holds no demonstration")
            self._cache = (key, b, s)
        return self._cache[1], self._cache[2]

    def sample(self, storage, batch_size: int) -> tuple[torch.Tensor, dict]:
        b, s = self._pairs(storage)
        pick = torch.randint(len(b), (batch_size,), generator=self._rng)
        return b[pick], {DEMO_INDEX: s[pick]}


class BucketSampler(_Stateless):
    """Each batch: a bucket drawn in proportion to its size, then graphs uniformly within it."""

    requires_shared_state = False

    def __init__(self, ratio: float = 1.5) -> None:
        self.ratio = ratio
        self._cache = None

    def sample(self, storage, batch_size: int) -> tuple[torch.Tensor, dict]:
        td = _storage_td(storage)
        key = (id(td), len(storage))
        if self._cache is None or self._cache[0] != key:
            n = td.get(K.NODE_MASK)[: len(storage)].sum(-1)
            buckets = size_buckets(n, self.ratio)
            self._cache = (key, buckets, torch.tensor([len(x) for x in buckets], dtype=torch.float))
        _, buckets, w = self._cache
        j = int(torch.multinomial(w, 1, generator=self._rng))
        grp = buckets[j]
        return grp[torch.randint(len(grp), (batch_size,), generator=self._rng)], {}
