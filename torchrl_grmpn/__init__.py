"""torchrl_grmpn: Graph-based Motion Planning Networks and their baselines as TorchRL components.

Subpackages are imported on first use (``tg.modules``, ``tg.envs``, ...), so ``import torchrl_grmpn``
stays light and a missing optional dependency only matters for the part that needs it.
"""
from __future__ import annotations

import importlib
import logging

from torchrl_grmpn import graphs

__version__ = "0.1.0"
logging.getLogger(__name__).addHandler(logging.NullHandler())

_SUBPACKAGES = ("data", "domains", "envs", "metrics", "modules", "objectives", "trainers", "planning", "report")
_FUNCTIONS = {"load_pretrained": "torchrl_grmpn.pretrained", "list_pretrained": "torchrl_grmpn.pretrained"}

__all__ = ["graphs", "__version__", *_SUBPACKAGES, *_FUNCTIONS]


def __getattr__(name: str):
    if name in _SUBPACKAGES:
        return importlib.import_module(f"torchrl_grmpn.{name}")
    if name in _FUNCTIONS:
        return getattr(importlib.import_module(_FUNCTIONS[name]), name)
    raise AttributeError(f"module 'torchrl_grmpn' has no attribute {name!r}")
