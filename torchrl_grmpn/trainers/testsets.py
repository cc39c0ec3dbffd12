r"""Evaluation of a trained planner on extra test datasets (a config's ``test_sets``).

Table 4 of the paper evaluates models trained on one dataset (200-node roadmaps, or the Tree-like
irregular graphs) on test sets of another (roadmaps of 200 and of 500 configurations), with a
larger number of processing steps :math:`k` on the larger graphs. A config's ``test_sets`` maps
a result name to ``{env, split, steps, threshold, nodes, starts, anytime}``: ``env`` is an env preset name or an
inline dataset config, ``anytime`` a bool (:mod:`~torchrl_grmpn.modules.anytime`; default: the model's own), ``steps``
an int, ``None`` (the model's own k) or ``"auto"``, in which case

.. math::
    k = \max\bigl(k_{\min},\ \lceil h_{\max} \rceil + m\bigr),

with :math:`h_{\max}` the longest hop count to the goal in that test set
(:func:`torchrl_grmpn.modules.steps.suggest_steps`), so that value information reaches every node.
"""
from __future__ import annotations

import logging
from typing import Any, Mapping

from omegaconf import DictConfig, OmegaConf

from torchrl_grmpn.data.presets import load_preset
from torchrl_grmpn.modules.steps import suggest_steps
from torchrl_grmpn.trainers.build import eval_kwargs_for_test, load_splits
from torchrl_grmpn.trainers.evaluation import evaluate_planner
from torchrl_grmpn.trainers.imitation import as_graph_batch

__all__ = ["resolve_env", "collect_test_sets", "evaluate_test_sets"]

log = logging.getLogger(__name__)


def resolve_env(env: Any) -> dict[str, Any]:
    """An env preset name (``"prm2d_500"``) or an inline dataset config, as a plain dict.

    Examples:
        >>> resolve_env("prm2d_500")["params"]["num_nodes"]
        500
        >>> resolve_env({"name": "x", "generator": "maze", "root": "data/x"})["root"]
        'data/x'
    """
    if isinstance(env, str):
        return load_preset(env)
    if isinstance(env, DictConfig):
        env = OmegaConf.to_container(env, resolve=True)
    if not isinstance(env, Mapping):
        raise TypeError(f"test set env must be a preset name or a mapping, got {type(env).__name__}")
    return dict(env)


def collect_test_sets(cfg: Any) -> dict[str, dict[str, Any]]:
    """The ``test_sets`` of a training config, each with its env resolved to a dict.

    Examples:
        >>> specs = collect_test_sets({"test_sets": {"big": {"env": "prm2d_500", "steps": "auto"}}})
        >>> specs["big"]["split"], specs["big"]["steps"], specs["big"]["env"]["name"]
        ('test', 'auto', 'prm2d_500')
    """
    sets = cfg.get("test_sets") if hasattr(cfg, "get") else None
    if not sets:
        return {}
    if isinstance(sets, DictConfig):
        sets = OmegaConf.to_container(sets, resolve=True)
    out = {}
    for name, spec in dict(sets).items():
        if not isinstance(spec, Mapping) or "env" not in spec:
            raise ValueError(f"test_sets.{name} must be a mapping with an 'env' entry, got {spec!r}")
        steps = spec.get("steps")
        if steps is not None and steps != "auto" and (isinstance(steps, bool) or not isinstance(steps, int)):
            raise ValueError(f"test_sets.{name}.steps must be an int, null or 'auto', got {steps!r}")
        if spec.get("anytime") is not None and not isinstance(spec["anytime"], bool):
            raise ValueError(f"test_sets.{name}.anytime must be true, false or null, got {spec['anytime']!r}")
        out[str(name)] = {**dict(spec), "env": resolve_env(spec["env"]), "split": str(spec.get("split", "test")),
                          "steps": steps}
    return out


def evaluate_test_sets(net, cfg: Any, *, generate: bool = True, workers: int = 1) -> dict[str, dict[str, float]]:
    """Metrics of ``net`` on every test set of ``cfg`` (each with a ``steps`` entry: the k used).

    Datasets missing on disk are generated first (``workers`` processes). Threshold, evaluation
    nodes and batch size default to those of ``cfg.trainer``.
    """

    base = eval_kwargs_for_test(cfg.get("trainer") or {})
    results = {}
    for name, spec in collect_test_sets(cfg).items():
        gb = as_graph_batch(load_splits(spec["env"], (spec["split"],), generate=generate, workers=workers)
                            [spec["split"]], f"test_sets.{name}")
        steps = spec["steps"]
        if steps == "auto" and getattr(net, "steps", None) != "auto":  # a model whose k is "auto" picks its own

            steps = suggest_steps(gb, minimum=int(getattr(net, "steps", 1)))  # never below the trained k
        kw = {**base, "steps": steps}
        for key in ("threshold", "nodes", "starts", "anytime"):
            if spec.get(key) is not None:
                kw[key] = spec[key]
        log.info("test set %s: %d graphs, k=%s%s", name, gb.batch_size[0], steps,
                 ", anytime" if kw.get("anytime") else "")
        m = evaluate_planner(net, gb, **kw)
        m["steps"] = float(steps) if isinstance(steps, int) else float("nan")  # None, or "auto" left to the model
        m["num_graphs"] = float(gb.batch_size[0])
        results[name] = m
    return results
