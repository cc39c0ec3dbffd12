"""Model files: a planner's weights plus the config that rebuilds it, written atomically, checked on load.

A model file is a ``torch.save`` of a plain dict (tensors, strings, numbers only), loaded with
``torch.load(weights_only=True)``:

``{"format": 2, "model": {"_target_": "torchrl_grmpn.modules.GrMPN", ...}, "state_dict": {...},
"meta": {...}, "checksum": "sha256:..."}``.

``checksum`` is the sha256 of the content (:func:`content_digest`: the model config, the meta and every
weight's name, dtype, shape and bytes). Loading refuses a damaged file with a :class:`CheckpointError`
(a ``ValueError``) that names the file and what is wrong, in three layers:

1. the zip archive ``torch.save`` writes must be whole: its end record present (a truncated copy
   fails here) and every member's CRC-32 right (a flipped byte in the weights or the pickle fails
   here, before ``torch.load`` sees it);
2. ``torch.load(weights_only=True)`` must read it and find a model file dict;
3. the content must hash to ``checksum``.

A byte flip that none of these sees lies in bytes that carry no content (zip alignment padding, a
timestamp): the file then loads exactly as written. Files of format 1 (no checksum, written before
checksums existed) still load, checked by layers 1 and 2; :func:`upgrade_model_file` rewrites one
with a checksum.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import pathlib
import zipfile
from typing import Any, Mapping

import torch
from hydra.utils import instantiate
from torch import nn

from torchrl_grmpn.data.atomic import atomic_path

__all__ = [
    "save_model",
    "load_model",
    "read_model_file",
    "build_model",
    "content_digest",
    "upgrade_model_file",
    "CheckpointError",
    "FORMAT",
]

log = logging.getLogger(__name__)

#: format written by :func:`save_model`; :func:`read_model_file` reads every format in ``_READABLE``
FORMAT = 2
_READABLE = (1, 2)


class CheckpointError(ValueError):
    """A model file that is damaged (truncated, flipped bytes), not a model file, or not the model asked for."""


def _plain(value: Any) -> Any:
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, (str, int, float, bool)) or value is None or torch.is_tensor(value):
        return value
    return str(value)


def _hash_value(h: "hashlib._Hash", value: Any) -> None:
    """Feed a plain value (dict / list / scalar / tensor) to ``h`` in a canonical, type-tagged form."""
    if torch.is_tensor(value):
        t = value.detach().cpu().contiguous()
        h.update(f"T{t.dtype}{list(t.shape)}".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    elif isinstance(value, Mapping):
        h.update(f"D{len(value)}".encode())
        for k in sorted(value, key=str):
            h.update(json.dumps(str(k)).encode())
            _hash_value(h, value[k])
    elif isinstance(value, (list, tuple)):
        h.update(f"L{len(value)}".encode())
        for v in value:
            _hash_value(h, v)
    else:
        h.update(("S" + json.dumps(value)).encode())  # str, int, float (repr round-trips), bool, None


def content_digest(payload: Mapping[str, Any]) -> str:
    """``"sha256:<hex>"`` of a model file's content: ``model``, ``meta`` and ``state_dict``.

    Weights are hashed by name, dtype, shape and bytes, so the digest does not depend on how
    ``torch.save`` laid the file out.

    Examples:
        >>> import torch
        >>> a = {"model": {}, "meta": {}, "state_dict": {"w": torch.zeros(2)}}
        >>> b = {"model": {}, "meta": {}, "state_dict": {"w": torch.tensor([0.0, 1e-45])}}
        >>> content_digest(a) == content_digest(a), content_digest(a) == content_digest(b)
        (True, False)
    """
    h = hashlib.sha256()
    for part in ("model", "meta", "state_dict"):
        h.update(part.encode())
        _hash_value(h, payload.get(part, {}))
    return "sha256:" + h.hexdigest()


def _write(path: pathlib.Path, payload: dict) -> pathlib.Path:
    with atomic_path(path) as tmp:
        torch.save(payload, tmp)
        with open(tmp, "rb+") as f:  # on disk before the rename
            os.fsync(f.fileno())
    return path


def save_model(
    path: str | os.PathLike,
    net: nn.Module,
    model: Mapping[str, Any] | None = None,
    meta: Mapping[str, Any] | None = None,
) -> pathlib.Path:
    """Write ``net``'s weights, its config ``model`` and ``meta`` to ``path`` atomically (temp + rename).

    The file carries the checksum of its content (:func:`content_digest`); a write that fails
    half-way (disk full, a killed process) leaves the previous file at ``path``, or none.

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
    if not isinstance(net, nn.Module):
        raise TypeError(f"net must be a torch.nn.Module, got {type(net).__name__}")
    if model is not None and not isinstance(model, Mapping):
        raise TypeError(f"model must be a mapping (the model config with '_target_'), got {type(model).__name__}")
    if meta is not None and not isinstance(meta, Mapping):
        raise TypeError(f"meta must be a mapping, got {type(meta).__name__}")
    payload = {
        "format": FORMAT,
        "model": _plain(dict(model or {})),
        "state_dict": {k: v.detach().cpu().clone() for k, v in net.state_dict().items()},
        "meta": _plain(dict(meta or {})),
    }
    payload["checksum"] = content_digest(payload)
    return _write(pathlib.Path(path), payload)


def _check_archive(path: pathlib.Path) -> None:
    """Layer 1: a whole zip archive whose members all pass their CRC-32 check."""
    try:
        with zipfile.ZipFile(path) as zf:
            bad = zf.testzip()
    except zipfile.BadZipFile as err:
        raise CheckpointError(
            f"model file {str(path)!r} is damaged or truncated: not a whole torch.save archive ({err})"
        ) from err
    except (OSError, EOFError, ValueError, RuntimeError, NotImplementedError) as err:  # zlib, odd headers
        raise CheckpointError(f"model file {str(path)!r} is damaged: its archive cannot be read ({err})") from err
    if bad is not None:
        raise CheckpointError(f"model file {str(path)!r} is damaged: archive member {bad!r} fails its CRC-32 check")


def read_model_file(path: str | os.PathLike, *, verify: bool = True) -> dict[str, Any]:
    """The dict stored by :func:`save_model` (``torch.load(weights_only=True)``), checked.

    Args:
        path: the model file.
        verify: check the archive and the content checksum (see the module docstring). ``False``
            skips both (a file you know is whole; ``torch.load`` errors still become
            :class:`CheckpointError`).

    Raises:
        FileNotFoundError: ``path`` does not exist.
        CheckpointError: the file is damaged, truncated, not a model file, or of an unknown format.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file {str(path)!r} does not exist")
    if verify:
        _check_archive(path)
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises RuntimeError, OSError, UnpicklingError, EOFError, ... on damage
        raise CheckpointError(
            f"model file {str(path)!r} cannot be read by torch.load(weights_only=True): "
            f"{type(err).__name__}: {err}"
        ) from err
    if not isinstance(payload, dict) or "state_dict" not in payload or not isinstance(payload["state_dict"], dict):
        raise CheckpointError(f"{str(path)!r} is not a torchrl_grmpn model file (a dict with 'state_dict')")
    fmt = payload.get("format")
    if fmt not in _READABLE:
        raise CheckpointError(f"{str(path)!r} has model file format {fmt!r}; this library reads {list(_READABLE)}")
    if fmt >= 2:
        stored = payload.get("checksum")
        if not isinstance(stored, str):
            raise CheckpointError(f"{str(path)!r} (format {fmt}) lacks its 'checksum'")
        if verify:
            got = content_digest(payload)
            if got != stored:
                raise CheckpointError(
                    f"model file {str(path)!r} is damaged: its content hashes to {got[:23]}..., "
                    f"the file says {stored[:23]}..."
                )
    else:
        log.debug("%s is a format-1 model file without a checksum (checked by its archive CRCs)", path)
    payload.setdefault("model", {})
    payload.setdefault("meta", {})
    return payload


def upgrade_model_file(path: str | os.PathLike, out: str | os.PathLike | None = None) -> pathlib.Path:
    """Rewrite a model file (format 1) in the current format, with its checksum; content unchanged.

    Writes ``out`` (default: ``path`` itself, atomically) and returns it.
    """
    payload = read_model_file(path)
    new = {"format": FORMAT, "model": payload["model"], "state_dict": payload["state_dict"], "meta": payload["meta"]}
    new["checksum"] = content_digest(new)
    return _write(pathlib.Path(out if out is not None else path), new)


def build_model(model: Mapping[str, Any]) -> nn.Module:
    """Instantiate a model from its config (``_target_`` + keyword arguments) with Hydra."""

    if not isinstance(model, Mapping):
        raise TypeError(f"model must be a mapping (a model config), got {type(model).__name__}")
    if "_target_" not in model:
        raise ValueError("model config must name its class in '_target_'")
    return instantiate(dict(model), _convert_="all")


def load_model(
    path: str | os.PathLike, *, strict: bool = True, expected: type | tuple[type, ...] | None = None
) -> nn.Module:
    """Rebuild the model stored at ``path``, load its weights, and return it in eval mode.

    Args:
        path: a :func:`save_model` file.
        strict: the weights must match the model's parameters one to one.
        expected: a class (or tuple) the stored model must be an instance of, e.g.
            ``tg.modules.GrMPN``.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        CheckpointError: the file is damaged (see :func:`read_model_file`), stores no model config,
            stores a model of another class than ``expected``, or weights that do not fit the model
            it names.
    """
    payload = read_model_file(path)
    spec = payload["model"]
    if not spec:
        raise CheckpointError(f"{str(path)!r} stores weights without a model config; "
                              "build the model and load 'state_dict'")
    if not isinstance(spec, Mapping) or "_target_" not in spec:
        raise CheckpointError(f"{str(path)!r} stores a model config without '_target_'")
    try:
        net = build_model(spec)
    except Exception as err:
        raise CheckpointError(f"{str(path)!r}: cannot build the model it names "
                              f"({spec.get('_target_')}): {err}") from err
    if expected is not None and not isinstance(net, expected):
        names = [c.__name__ for c in (expected if isinstance(expected, tuple) else (expected,))]
        raise CheckpointError(
            f"{str(path)!r} holds a {type(net).__name__} ({spec['_target_']}); expected {' or '.join(names)}"
        )
    try:
        net.load_state_dict(payload["state_dict"], strict=strict)
    except RuntimeError as err:
        raise CheckpointError(
            f"{str(path)!r}: its weights do not fit the {type(net).__name__} its config names "
            f"(a checkpoint of another model class?): {err}"
        ) from err
    net.eval()
    return net
