"""Datasets: the memmapped writer (:func:`generate`), the reader (:func:`load`), TorchRL datasets.

``tg.data.generate("maze", out="data/maze16", size=16, num=1000, seed=0, workers=2)`` writes a
dataset; ``tg.data.load(path)`` reads it back (sha256-checked); ``tg.data.replay_buffer(path)`` and
``torchrl.data.datasets.load_dataset("grmpn:<path or preset>")`` serve it as a TorchRL replay buffer.
"""
from torchrl_grmpn.data.collate import DEMO_START, collate, demo_mask
from torchrl_grmpn.data.manifest import ManifestError
from torchrl_grmpn.data.presets import generate_preset, list_presets, load_preset
from torchrl_grmpn.data.reader import GraphDataset, GraphSplit, load
from torchrl_grmpn.data.samplers import DEMO_INDEX, BucketSampler, DemoSampler, GraphSampler, size_buckets
from torchrl_grmpn.data.torchrl_dataset import GrMPNExperienceReplay, replay_buffer
from torchrl_grmpn.data.writer import generate, item_rng

__all__ = [
    "generate",
    "load",
    "GraphDataset",
    "GraphSplit",
    "GrMPNExperienceReplay",
    "replay_buffer",
    "GraphSampler",
    "DemoSampler",
    "BucketSampler",
    "size_buckets",
    "collate",
    "demo_mask",
    "item_rng",
    "ManifestError",
    "DEMO_START",
    "DEMO_INDEX",
    "load_preset",
    "list_presets",
    "generate_preset",
]
