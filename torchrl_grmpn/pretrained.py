"""Shipped pretrained planners: ``tg.list_pretrained()`` and ``tg.load_pretrained(name)``.

Each checkpoint is a small :func:`~torchrl_grmpn.checkpoints.save_model` file
``torchrl_grmpn/pretrained/<name>.pt`` (weights + the model config), loaded with
``torch.load(weights_only=True)``, which carries the checksum of its content: a damaged copy is
refused with a :class:`~torchrl_grmpn.checkpoints.CheckpointError` that names it. ``grmpn reproduce`` writes the
rows' best models, and ``grmpn ship NAME PRESET`` ships one: it copies the model here and writes its
entry in ``pretrained/index.json``, refusing a run that its preset no longer matches. The index says
where each checkpoint came from. Its ``steps`` entry, when present, is the number of processing steps
the model was validated and tested at (a model trained over a range of k, see
``GrMPNImitationLoss(train_steps=...)``), or ``"auto"``, and becomes the loaded planner's default ``k``;
its ``anytime`` entry, when present, the default of ``anytime`` (:mod:`torchrl_grmpn.modules.anytime`).
The paper's models (GrMPN-GAT/GN) load with ``anytime=True``, so that more steps never make their greedy
walk costlier; GrMPN-BF (``grmpn-bf-*``, :mod:`torchrl_grmpn.modules.bellman`) runs to its fixed point and
needs none. The ``test`` numbers of the index were measured as the paper's tables are, without it.

``grmpn-bf-general`` (GrMPN-BF on a mix of graph families and sizes, :mod:`torchrl_grmpn.trainers.generalist`,
``grmpn generalist --recipe bf``) is the default planner for a user's own graph: it plans zero-shot on graphs 25x its
training graphs (docs/results.md, "Planning at scale"); ``grmpn-general`` is the GrMPN-GAT generalist.
``grmpn-bf-maze16`` is GrMPN-BF trained on 16x16 mazes only. ``grmpn-bf-baxter`` (Table 5's GrMPN-BF row),
``grmpn-gat-baxter`` and ``grmpn-gn-baxter`` (its MLP-GrMPN-GAT and MLP-GrMPN-GN rows) plan Baxter arm motions on 7-D
PRM* roadmaps (:func:`torchrl_grmpn.planning.plan_arm_motion`).
"""
from __future__ import annotations

import json
import logging
import os
import pathlib
import pickle
import re
import shutil
from typing import Any, Mapping

from torch import nn

from torchrl_grmpn.checkpoints import load_model
from torchrl_grmpn.data.atomic import atomic_path, write_json_atomic

__all__ = ["list_pretrained", "load_pretrained", "load_planner", "pretrained_index", "publish", "check_name",
           "PRETRAINED_DIR"]

log = logging.getLogger(__name__)

#: where shipped checkpoints live (package data)
PRETRAINED_DIR = pathlib.Path(__file__).resolve().parent / "pretrained"
_NAME = re.compile(r"^[a-z0-9][a-z0-9._-]*$")


def list_pretrained() -> list[str]:
    """Names of the shipped checkpoints, sorted.

    Examples:
        >>> isinstance(list_pretrained(), list)
        True
    """
    if not PRETRAINED_DIR.is_dir():
        return []
    return sorted(p.stem for p in PRETRAINED_DIR.glob("*.pt"))


def pretrained_index() -> dict[str, dict]:
    """The shipped ``pretrained/index.json``: each checkpoint's provenance, test numbers and load defaults.

    Raises:
        ValueError: the index is not a JSON object of entries (reinstall the package).

    Examples:
        >>> isinstance(pretrained_index(), dict)
        True
    """
    index = PRETRAINED_DIR / "index.json"
    try:
        entries = json.loads(index.read_text()) if index.is_file() else {}
    except json.JSONDecodeError as err:
        raise ValueError(f"{str(index)!r} is not a valid pretrained index (reinstall the package): {err}") from err
    if not isinstance(entries, dict) or not all(isinstance(e, dict) for e in entries.values()):
        raise ValueError(f"{str(index)!r} is not a valid pretrained index (reinstall the package): "
                         "not an object of entries")
    return entries


def load_pretrained(name: str) -> nn.Module:
    """Build and load the shipped planner ``name`` (in eval mode, its default k the one it was tested at).

    Raises:
        ValueError: ``name`` is not a shipped checkpoint (the message lists those that are).
        CheckpointError: the shipped file is damaged (a ``ValueError``; reinstall the package).

    Examples:
        >>> load_pretrained("no-such-model")
        Traceback (most recent call last):
        ...
        ValueError: unknown pretrained model 'no-such-model'; available: ...
    """
    check_name(name)
    names = list_pretrained()
    if name not in names:
        raise ValueError(f"unknown pretrained model {name!r}; available: {names or 'none shipped'}")
    net = load_model(PRETRAINED_DIR / f"{name}.pt")
    entry = pretrained_index().get(name, {})
    steps, anytime = entry.get("steps"), entry.get("anytime")
    if steps is not None:
        net.steps = steps if steps == "auto" else int(steps)
    if anytime is not None:
        net.anytime = bool(anytime)
    return net


def check_name(name: Any) -> str:
    """``name`` when it is a valid checkpoint name (lower-case letters, digits, ``.``, ``_``, ``-``).

    Examples:
        >>> check_name("grmpn-gat-maze16")
        'grmpn-gat-maze16'
    """
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"name must be a checkpoint name like 'grmpn-gat-maze16', got {name!r}")
    return name


def load_planner(name: str | os.PathLike) -> nn.Module:
    """The planner of a model file (a path) or of a shipped checkpoint (a name of :func:`list_pretrained`).

    Raises:
        ValueError: neither a loadable model file nor a shipped checkpoint's name (the message says which
            names are shipped, or why the file does not load).

    Examples:
        >>> load_planner("no-such-model")
        Traceback (most recent call last):
        ...
        ValueError: no such file, and no shipped checkpoint of that name (shipped: ...)
    """
    path = pathlib.Path(name)
    if path.is_file():
        try:
            return load_model(path)
        except (RuntimeError, EOFError, pickle.UnpicklingError, KeyError, ValueError, TypeError) as err:
            text = " ".join((str(err.args[0]) if isinstance(err, KeyError) and err.args else str(err)).split())
            raise ValueError(f"cannot load it as a model file ({text or type(err).__name__})") from err
    if str(name) not in list_pretrained():
        raise ValueError(f"no such file, and no shipped checkpoint of that name "
                         f"(shipped: {', '.join(list_pretrained()) or 'none'})")
    return load_pretrained(str(name))


def publish(model_file: str | os.PathLike, name: str, entry: Mapping[str, Any], *,
            target: str | os.PathLike = PRETRAINED_DIR) -> dict:
    """Ship ``model_file`` as the checkpoint ``name``: copy it to ``<target>/<name>.pt`` and write ``entry``
    as ``name``'s entry of ``<target>/index.json``; both files atomically. Returns the entry.

    Examples:
        >>> import tempfile, json
        >>> with tempfile.TemporaryDirectory() as d:
        ...     _ = pathlib.Path(d, "m.pt").write_bytes(b"weights")
        ...     _ = publish(f"{d}/m.pt", "tiny", {"env": "maze16"}, target=d)
        ...     json.loads(pathlib.Path(d, "index.json").read_text())
        {'tiny': {'env': 'maze16'}}
    """
    check_name(name)
    target = pathlib.Path(target)
    with atomic_path(target / f"{name}.pt") as tmp:
        shutil.copyfile(model_file, tmp)
    index_path = target / "index.json"
    index = json.loads(index_path.read_text()) if index_path.is_file() else {}
    index[name] = dict(entry)
    write_json_atomic(index_path, index)  # names sorted, as every key
    log.info("published %s from %s", name, model_file)
    return index[name]
