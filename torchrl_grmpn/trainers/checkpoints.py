"""Model files: a planner's weights plus the config that rebuilds it, written atomically.

A model file is a ``torch.save`` of a plain dict (tensors, strings, numbers only), loaded with
``torch.load(weights_only=True)``:

``{"format": 1, "model": {"_target_": "torchrl_grmpn.modules.GrMPN", ...}, "state_dict": {...},
"meta": {...}}``.
"""
from __future__ import annotations

import os
import pathlib
from typing import Any, Mapping

import torch
from torch import nn

from torchrl_grmpn.data.atomic import atomic_path

__all__ = ["save_model", "load_model", "read_model_file", "build_model"]

FORMAT = 1


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None or torch.is_tensor(value):
        return value
    return str(value)


def save_model(
    path: str | os.PathLike,
    net: nn.Module,
    model: Mapping[str, Any] | None = None,
    meta: Mapping[str, Any] | None = None,
) -> pathlib.Path:
    """Write ``net``'s weights, its config ``model`` and ``meta`` to ``path`` atomically (temp + rename).

    Examples:
        >>> import tempfile, torch
        >>> net = torch.nn.Linear(2, 1)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     p = save_model(f"{d}/m.pt", net, {"_target_": "torch.nn.Linear", "in_features": 2,
        ...                                       "out_features": 1}, meta={"acc": 99.0})
        ...     net2 = load_model(p)
        >>> torch.equal(net2.weight, net.weight)
        True
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "model": _plain(dict(model or {})),
        "state_dict": {k: v.detach().cpu().clone() for k, v in net.state_dict().items()},
        "meta": _plain(dict(meta or {})),
    }
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
    return path


def read_model_file(path: str | os.PathLike) -> dict[str, Any]:
    """The dict stored by :func:`save_model` (``torch.load(weights_only=True)``)."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file {str(path)!r} does not exist")
    payload = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(payload, dict) or payload.get("format") != FORMAT or "state_dict" not in payload:
        raise ValueError(f"{str(path)!r} is not a torchrl_grmpn model file (format {FORMAT})")
    return payload


def build_model(model: Mapping[str, Any]) -> nn.Module:
    """Instantiate a model from its config (``_target_`` + keyword arguments) with Hydra."""
    from hydra.utils import instantiate

    if "_target_" not in model:
        raise ValueError("model config must name its class in '_target_'")
    return instantiate(dict(model), _convert_="all")


def load_model(path: str | os.PathLike, *, strict: bool = True) -> nn.Module:
    """Rebuild the model stored at ``path`` and load its weights."""
    payload = read_model_file(path)
    if not payload["model"]:
        raise ValueError(f"{str(path)!r} stores weights without a model config; build the model and load 'state_dict'")
    net = build_model(payload["model"])
    net.load_state_dict(payload["state_dict"], strict=strict)
    net.eval()
    return net
