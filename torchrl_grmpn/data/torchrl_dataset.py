"""The datasets as TorchRL datasets: a :class:`BaseDatasetExperienceReplay` under the ``grmpn`` prefix.

``torchrl.data.datasets.load_dataset("grmpn:<path or preset>", split="train", batch_size=32)`` opens a
generated dataset (or generates a preset that is missing, like other TorchRL datasets download) as a
:class:`~torchrl.data.TensorDictReplayBuffer` over the split's memmapped storage
(:class:`~torchrl.data.TensorStorage` of the memmapped TensorDict: nothing is copied into RAM).
Samples are graph batches (design §3 keys); with ``trim=True`` each batch drops the padding it does
not need (the default when the split's padding waste passes 1.5x, together with size buckets).

Examples:
    >>> import tempfile, torchrl_grmpn as tg
    >>> from torchrl.data.datasets import load_dataset
    >>> with tempfile.TemporaryDirectory() as d:
    ...     path = tg.data.generate("maze", f"{d}/m", num=5, size=8, progress=False)
    ...     rb = load_dataset(f"grmpn:{path}", batch_size=3)
    ...     rb.sample()["graph", "nbr"].shape[0], len(rb)
    (3, 5)
"""
from __future__ import annotations

import logging
from pathlib import Path
from typing import Callable

from torchrl.data.datasets import register_dataset
from torchrl.data.datasets.common import BaseDatasetExperienceReplay
from torchrl.data.replay_buffers import ImmutableDatasetWriter, Sampler, TensorStorage

from torchrl_grmpn.graphs.batching import trim as _trim
from torchrl_grmpn.data.manifest import MANIFEST
from torchrl_grmpn.data.presets import generate_preset, list_presets, load_preset
from torchrl_grmpn.data.reader import WASTE_THRESHOLD, load
from torchrl_grmpn.data.samplers import BucketSampler, DemoSampler, GraphSampler

__all__ = ["GrMPNExperienceReplay", "replay_buffer"]

log = logging.getLogger(__name__)


def _resolve(dataset_id: str, root: str | None, download: bool, workers: int) -> Path:
    path = Path(dataset_id) if root is None else Path(root) / dataset_id
    if (path / MANIFEST).is_file():
        return path

    if dataset_id in list_presets():
        preset = load_preset(dataset_id)
        path = Path(preset["root"]) if root is None else Path(root) / dataset_id
        if not (path / MANIFEST).is_file():
            if not download:
                raise FileNotFoundError(f"preset {dataset_id!r} is not generated at {path}; pass download=True")
            generate_preset(dataset_id, out=path, workers=workers)
        return path
    raise FileNotFoundError(f"dataset_id={dataset_id!r} is neither a dataset directory nor a preset ({list_presets()})")


class GrMPNExperienceReplay(BaseDatasetExperienceReplay):
    """One split of a generated graph dataset as a TorchRL replay buffer.

    Args:
        dataset_id: a dataset directory, or an env preset name (``"maze16_1000"``).
        batch_size: default batch size of :meth:`sample`.
        root: directory the ``dataset_id`` is relative to (presets: where they are generated).
        split: ``"train"``, ``"val"``, ``"test"``, ...
        sampler: ``"graph"`` (uniform over graphs), ``"graph_without_replacement"``, ``"demo"``
            (uniform over demonstrations), ``"bucket"`` (size buckets), or a torchrl Sampler.
            Default: ``"bucket"`` when the padding waste passes 1.5x, else ``"graph"``.
        trim: drop unneeded padding from every batch (default: when bucketing).
        download: generate a missing preset.
        verify: check the manifest's sha256 digests.
    """

    def __init__(
        self,
        dataset_id: str,
        batch_size: int | None = None,
        *,
        root: str | None = None,
        split: str = "train",
        sampler: str | Sampler | None = None,
        trim: bool | None = None,
        download: bool = True,
        verify: bool = True,
        workers: int = 1,
        transform=None,
        prefetch: int | None = None,
        collate_fn: Callable | None = None,
    ):
        self.dataset_id = str(dataset_id)
        self.root = root
        self.split_name = split
        self._path = _resolve(self.dataset_id, root, download, workers)
        self.dataset = load(self._path, verify=verify)
        self.graph_split = self.dataset.split(split)
        waste = self.graph_split.padding_waste()
        if sampler is None:
            sampler = "bucket" if waste > WASTE_THRESHOLD else "graph"
        if isinstance(sampler, str):
            choices = {
                "graph": lambda: GraphSampler(True),
                "graph_without_replacement": lambda: GraphSampler(False),
                "demo": DemoSampler,
                "bucket": BucketSampler,
            }
            if sampler not in choices:
                raise ValueError(f"sampler must be one of {sorted(choices)} or a torchrl Sampler, got {sampler!r}")
            trim = (sampler == "bucket") if trim is None else trim
            sampler = choices[sampler]()
        elif not isinstance(sampler, Sampler):
            raise TypeError(f"sampler must be a name or a torchrl Sampler, got {type(sampler).__name__}")
        if collate_fn is None and trim:
            collate_fn = _trim
        storage = TensorStorage(self.graph_split.storage)
        super().__init__(
            storage=storage,
            sampler=sampler,
            writer=ImmutableDatasetWriter(),
            batch_size=batch_size,
            transform=transform,
            prefetch=prefetch,
            collate_fn=collate_fn,
        )

    @property
    def data_path(self) -> Path:
        return self._path / self.split_name

    @property
    def data_path_root(self) -> Path:
        return self._path

    def _is_downloaded(self) -> bool:
        return (self._path / MANIFEST).is_file()


def replay_buffer(
    path: str, batch_size: int | None = None, split: str = "train", sampler=None, **kwargs
) -> GrMPNExperienceReplay:
    """Shortcut for :class:`GrMPNExperienceReplay` (``path`` a dataset directory or preset name)."""
    return GrMPNExperienceReplay(str(path), batch_size, split=split, sampler=sampler, **kwargs)


register_dataset("grmpn", "torchrl_grmpn.data.torchrl_dataset:GrMPNExperienceReplay", replace=True)
