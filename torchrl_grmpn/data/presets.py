"""Env presets: the YAML files of ``torchrl_grmpn/configs/env`` (the repository's ``envs/``).

Schema (every field required; the trainer's config dataclass has exactly these)::

    name: maze16_1000
    generator: maze
    params: {size: 16, cost: gppn, num_demos: 7}
    splits: {train: 1000, val: 200, test: 1000}
    split_params: {}
    seed: 0
    root: data/maze16_1000

Examples:
    >>> p = load_preset("maze16_1000")
    >>> p["generator"], p["params"]["size"], p["splits"]["train"]
    ('maze', 16, 1000)
"""
from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

import yaml

from torchrl_grmpn.data.writer import generate

__all__ = ["PRESET_FIELDS", "preset_dir", "list_presets", "load_preset", "generate_preset"]

PRESET_FIELDS = ("name", "generator", "params", "splits", "split_params", "seed", "root")


def preset_dir() -> Path:
    """Folder of the shipped env presets."""
    return Path(str(resources.files("torchrl_grmpn") / "configs" / "env"))


def _dataset_presets() -> dict[str, Path]:
    out = {}
    for p in sorted(preset_dir().glob("*.yaml")):
        try:
            data = yaml.safe_load(p.read_text())
        except yaml.YAMLError:
            continue
        if isinstance(data, dict) and "generator" in data and "splits" in data:
            out[p.stem] = p
    return out


def list_presets() -> list[str]:
    """Names of the env presets that describe a generated dataset."""
    return sorted(_dataset_presets())


def load_preset(name: str) -> dict:
    """The preset ``name`` as a dict (ValueError naming the known presets, or the missing field)."""
    presets = _dataset_presets()
    if name not in presets:
        raise ValueError(f"unknown env preset {name!r}; known: {sorted(presets)}")
    data = yaml.safe_load(presets[name].read_text())
    missing = [f for f in PRESET_FIELDS if f not in data]
    if missing:
        raise ValueError(f"env preset {presets[name]} lacks the fields {missing}")
    data["params"] = dict(data["params"] or {})
    data["split_params"] = dict(data["split_params"] or {})
    return data


def generate_preset(
    name: str, *, out: str | os.PathLike | None = None, workers: int = 1, progress: bool = True, overwrite: bool = False
) -> Path:
    """Generate the dataset of preset ``name`` into ``out`` (default: the preset's ``root``)."""

    p = load_preset(name)
    return generate(
        p["generator"],
        p["root"] if out is None else out,
        splits=p["splits"],
        seed=int(p["seed"]),
        workers=workers,
        split_params=p["split_params"],
        progress=progress,
        overwrite=overwrite,
        **p["params"],
    )
