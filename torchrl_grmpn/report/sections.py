"""A generated block of a markdown page: the text between two marker lines, rewritten in place.

A page keeps its own prose around the block; a command that regenerates the block (``grmpn reproduce scale``,
``grmpn reproduce hidden``) replaces only what lies between its two markers, and appends a new section with the
block where the page has none yet.
"""
from __future__ import annotations

import os
import pathlib

from torchrl_grmpn.data.atomic import write_text_atomic

__all__ = ["write_marked_block"]


def write_marked_block(path: str | os.PathLike, marker: str, block: str, heading: str) -> pathlib.Path:
    """Put ``block`` between the two ``marker`` lines of ``path`` (or append ``## heading`` with it), atomically.

    Examples:
        >>> import tempfile
        >>> page = pathlib.Path(tempfile.mkdtemp()) / "results.md"
        >>> _ = page.write_text("# Results\\n\\nprose\\n<!-- x -->\\nold\\n<!-- x -->\\nmore prose\\n")
        >>> print(write_marked_block(page, "<!-- x -->", "new", "X").read_text())
        # Results
        <BLANKLINE>
        prose
        <!-- x -->
        new
        <!-- x -->
        more prose
        <BLANKLINE>
    """
    path = pathlib.Path(path)
    text = path.read_text() if path.exists() else ""
    marked = f"{marker}\n{block}\n{marker}"
    parts = text.split(marker)
    if len(parts) == 3:
        text = parts[0] + marked + parts[2]
    else:
        text = text.rstrip("\n") + f"\n\n## {heading}\n\n" + marked + "\n"
    return write_text_atomic(path, text)
