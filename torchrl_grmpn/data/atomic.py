"""Atomic file writes: write a temporary file beside the target, then rename it into place.

Every file the library writes for later reading (dataset manifests, checkpoints, metrics, figures,
the results file) goes through :func:`atomic_path`, so a run killed midway leaves the old file or
none, never a truncated one that reads as valid.
"""
from __future__ import annotations

import json
import os
import pathlib
import stat
import tempfile
import threading
from contextlib import contextmanager
from typing import Any, Callable, Iterator

__all__ = ["atomic_path", "write_json_atomic", "write_text_atomic"]


_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    """The process umask (read by setting and restoring it, under a lock)."""
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[pathlib.Path]:
    """Yield a fresh temporary path beside ``path``; on success rename it onto ``path``, on error remove it.

    The temporary name keeps ``path``'s suffix last (``.name.<random>.tmp.png``), so writers that pick
    a format from the suffix (``savefig``) still do. The parent directory is created if missing.

    Examples:
        >>> import pathlib, tempfile
        >>> target = pathlib.Path(tempfile.mkdtemp()) / "out.txt"
        >>> with atomic_path(target) as tmp:
        ...     _ = tmp.write_text("done")
        >>> target.read_text(), sorted(p.name for p in target.parent.iterdir())
        ('done', ['out.txt'])
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp = pathlib.Path(name)
    # mkstemp makes the file private (0600); give it the mode a plain open() would (0666 less the umask),
    # or the mode of the file it replaces, so that shipped or shared files stay readable
    try:
        os.chmod(tmp, stat.S_IMODE(path.stat().st_mode) if path.exists() else 0o666 & ~_umask())
    except OSError:  # pragma: no cover - a filesystem without modes
        pass
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> pathlib.Path:
    """Write ``text`` to ``path`` atomically, flushed to disk before the rename; returns the path."""
    with atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
    return pathlib.Path(path)


def write_json_atomic(path: str | os.PathLike, obj: Any, *, sort_keys: bool = True,
                      default: Callable[[Any], Any] | None = None) -> None:
    """Write ``obj`` as indented JSON (and a final newline) to ``path`` atomically.

    Keys are sorted unless ``sort_keys=False``; ``default`` converts what JSON cannot hold (as in
    :func:`json.dump`). An interrupted write leaves ``path`` as it was.
    """
    write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=sort_keys, default=default) + "\n")
