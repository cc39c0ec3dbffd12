r"""Dataset reader: ``tg.data.load(path)`` checks the manifest and serves memmapped graph batches.

Indexing reads only the requested rows from the memmapped files, so the resident memory of a reader
is bounded by the batches it holds, not by the dataset size. Every batch is a design §3 graph batch
(``batch_size=[B]``, also for a single index) padded to the split's ``N`` and ``K``; pass
``trim=True`` to :meth:`GraphSplit.get` to drop the padding a batch does not need.

Padding waste of a split is

.. math::
    w = \frac{B \, N_{\max}}{\sum_b n_b},

and :meth:`GraphSplit.batches` buckets graphs by size when :math:`w > 1.5`.
"""
from __future__ import annotations

import logging
import os
from pathlib import Path
from typing import Iterator

import torch
from tensordict import TensorDict, TensorDictBase

from torchrl_grmpn.graphs import keys as K
from torchrl_grmpn.graphs.batching import trim as _trim
from torchrl_grmpn.data.manifest import read_manifest, verify as _verify
from torchrl_grmpn.data.samplers import size_buckets

__all__ = ["load", "GraphDataset", "GraphSplit", "WASTE_THRESHOLD"]

log = logging.getLogger(__name__)

#: padding waste above which batches are bucketed by size
WASTE_THRESHOLD = 1.5


class GraphSplit:
    """One split of a dataset: a memmapped graph batch with sequence-style indexing.

    Examples:
        >>> import tempfile, torchrl_grmpn as tg
        >>> with tempfile.TemporaryDirectory() as d:
        ...     ds = tg.data.load(tg.data.generate("maze", f"{d}/m", num=4, size=8, progress=False))
        ...     sp = ds.split("train")
        ...     len(sp), sp[1].batch_size, sp[torch.tensor([0, 3])].batch_size
        (4, torch.Size([1]), torch.Size([2]))
    """

    def __init__(self, path: str | os.PathLike, name: str, info: dict):
        self.path = Path(path)
        self.name = name
        self.info = dict(info)
        self._td: TensorDictBase | None = None
        self._num_nodes: torch.Tensor | None = None

    @property
    def storage(self) -> TensorDictBase:
        """The memmapped TensorDict of the whole split (``batch_size=[len(split)]``)."""
        if self._td is None:
            if self.info.get("count", 0) == 0:
                raise ValueError(f"split {self.name!r} is empty")
            self._td = TensorDict.load_memmap(self.path)
            self._td.lock_()
        return self._td

    def __len__(self) -> int:
        return int(self.info.get("count", 0))

    def __repr__(self) -> str:
        return (f"GraphSplit({self.name!r}, len={len(self)}, N={self.info.get('num_nodes')}, "
                f"K={self.info.get('num_slots')})")

    def get(self, index, trim: bool = False) -> TensorDictBase:
        """Rows ``index`` (int, slice, list or long/bool tensor) as an in-memory graph batch."""
        if isinstance(index, bool):
            raise TypeError("index must be an int, a slice or an index tensor, got bool")
        if isinstance(index, int):
            n = len(self)
            if not -n <= index < n:
                raise IndexError(f"index {index} is out of range for split {self.name!r} of length {n}")
            index = slice(index % n, index % n + 1)
        elif isinstance(index, (list, tuple)):
            index = torch.as_tensor(index, dtype=torch.long)
        elif not isinstance(index, (slice, torch.Tensor)):
            raise TypeError(f"index must be an int, a slice or an index tensor, got {type(index).__name__}")
        td = self.storage[index]
        td = td.clone() if td.is_memmap() or td.is_locked else td
        if td.batch_dims != 1 or td.batch_size[0] == 0:
            if td.batch_dims != 1:
                raise TypeError("index must select along the first dimension")
            return td
        return _trim(td) if trim else td

    def __getitem__(self, index) -> TensorDictBase:
        return self.get(index)

    def __iter__(self) -> Iterator[TensorDictBase]:
        for i in range(len(self)):
            yield self.get(i)

    @property
    def num_nodes(self) -> torch.Tensor:
        """Real node count of every graph ``[len]`` (long)."""
        if self._num_nodes is None:
            self._num_nodes = self.storage.get(K.NODE_MASK).sum(-1)
        return self._num_nodes

    def padding_waste(self) -> float:
        """``len * N / sum(num_nodes)``: 1.0 when every graph fills the padding."""
        n = self.num_nodes
        return float(len(n) * self.storage.get(K.NODE_MASK).shape[1] / max(int(n.sum()), 1))

    def batches(
        self, batch_size: int, *, shuffle: bool = False, seed: int = 0, bucket: bool | None = None,
        drop_last: bool = False,
    ) -> Iterator[TensorDictBase]:
        """Iterate over trimmed batches; size-bucketed when ``bucket`` (default: waste > 1.5).

        Examples:
            >>> import tempfile, torchrl_grmpn as tg
            >>> with tempfile.TemporaryDirectory() as d:
            ...     sp = tg.data.load(tg.data.generate("maze", f"{d}/m", num=5, size=8, progress=False)).split("train")
            ...     [b.batch_size[0] for b in sp.batches(2)]
            [2, 2, 1]
        """

        if not isinstance(batch_size, int) or batch_size < 1:
            raise ValueError(f"batch_size must be an int >= 1, got {batch_size!r}")
        if bucket is None:
            bucket = self.padding_waste() > WASTE_THRESHOLD
        g = torch.Generator().manual_seed(seed)
        if bucket:
            groups = size_buckets(self.num_nodes)
        else:
            groups = [torch.arange(len(self))]
        chunks = []
        for grp in groups:
            if shuffle:
                grp = grp[torch.randperm(len(grp), generator=g)]
            for a in range(0, len(grp), batch_size):
                part = grp[a : a + batch_size]
                if drop_last and len(part) < batch_size:
                    continue
                chunks.append(part)
        if shuffle:
            chunks = [chunks[i] for i in torch.randperm(len(chunks), generator=g).tolist()]
        for part in chunks:
            yield self.get(part.sort().values, trim=True)


class GraphDataset:
    """A generated dataset: its manifest and its splits.

    ``len(ds)`` and ``ds[i]`` refer to the default split (``"train"`` when present, else the first one).
    """

    def __init__(self, path: str | os.PathLike, manifest: dict):
        self.path = Path(path)
        self.manifest = manifest
        self._splits = {s: GraphSplit(self.path / s, s, info) for s, info in manifest["splits"].items()}

    @property
    def splits(self) -> list[str]:
        """Split names (sorted)."""
        return list(self._splits)

    @property
    def keys(self) -> list[tuple[str, ...] | str]:
        """The entries the dataset stores, as graph-batch keys (``("graph", "x")``, ``("expert", "cost")``, ...).

        From the manifest's ``"keys"``; a dataset written before that field read them from its first
        non-empty split.
        """
        names = self.manifest.get("keys")
        if names is None:
            split = next((sp for sp in self._splits.values() if len(sp)), None)
            return [] if split is None else sorted(split.storage.keys(include_nested=True, leaves_only=True), key=str)
        return [tuple(n.split("/")) if "/" in n else n for n in names]

    def has(self, key) -> bool:
        """Whether the dataset stores ``key`` (e.g. ``tg.graphs.keys.EXPERT_COST``: a hidden cost)."""
        return key in self.keys

    @property
    def default_split(self) -> str:
        return "train" if "train" in self._splits else self.splits[0]

    def split(self, name: str) -> GraphSplit:
        """The split ``name`` (ValueError listing the available ones)."""
        if name not in self._splits:
            raise ValueError(f"split {name!r} is not in dataset {self.path}; available: {self.splits}")
        return self._splits[name]

    def __len__(self) -> int:
        return len(self.split(self.default_split))

    def __getitem__(self, index) -> TensorDictBase:
        return self.split(self.default_split)[index]

    def __repr__(self) -> str:
        counts = {s: len(sp) for s, sp in self._splits.items()}
        return f"GraphDataset({str(self.path)!r}, generator={self.manifest['generator']!r}, splits={counts})"


def load(path: str | os.PathLike, *, verify: bool = True) -> GraphDataset:
    """Open the dataset at ``path``; with ``verify`` every file's sha256 is checked against the manifest.

    Raises:
        ManifestError (a ValueError): when ``path`` is not a finished dataset or a file was modified.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a path to a dataset directory, got {type(path).__name__}")
    man = _verify(path) if verify else read_manifest(path)
    return GraphDataset(path, man)
