"""Progress bars, on a terminal only: the one place the package makes a tqdm bar.

A bar draws when it is wanted (``enabled``) and standard error is a terminal. Run into a log file or CI
(``make demo > log 2>&1``), every bar is off, and the log holds the log lines alone (one per epoch when
training), not one redrawn bar line per batch.

Examples:
    >>> bar = progress_bar(total=3, desc="demo")
    >>> bar.update(3); bar.close()
    >>> progress_bar(range(2), enabled=False).disable
    True
"""
from __future__ import annotations

import sys
from typing import Any, Iterable

from tqdm.auto import tqdm

__all__ = ["progress_bar", "on_terminal"]


def on_terminal() -> bool:
    """Whether standard error is a terminal (where a redrawn bar reads as one line)."""
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


def progress_bar(iterable: Iterable | None = None, *, total: int | None = None, desc: str | None = None,
                 unit: str = "it", enabled: bool = True, **kwargs: Any) -> tqdm:
    """A tqdm bar that draws only when ``enabled`` and standard error is a terminal (:func:`on_terminal`)."""
    return tqdm(iterable, total=total, desc=desc, unit=unit, dynamic_ncols=True,
                disable=not (enabled and on_terminal()), **kwargs)
