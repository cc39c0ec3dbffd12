"""``manifest.json``: what a dataset directory holds, and the sha256 of every file in it.

A directory is a dataset only when its manifest exists, names this format, and every listed file
has the listed digest. The manifest is the last file written (atomically) before the temporary
directory is renamed into place, so a run killed midway never leaves a directory that loads.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from torchrl_grmpn.data.atomic import write_json_atomic

__all__ = ["ManifestError", "MANIFEST", "FORMAT", "FORMAT_VERSION", "sha256_file", "file_digests", "write_json_atomic",
           "read_manifest", "verify"]

MANIFEST = "manifest.json"
FORMAT = "torchrl_grmpn.graph-dataset"
FORMAT_VERSION = 1


class ManifestError(ValueError):
    """A dataset directory whose manifest is missing, malformed, or does not match its files."""


def sha256_file(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    """Hex sha256 of a file, read in ``chunk``-byte blocks.

    Examples:
        >>> import tempfile, os
        >>> with tempfile.TemporaryDirectory() as d:
        ...     p = os.path.join(d, "x")
        ...     _ = open(p, "wb").write(b"abc")
        ...     sha256_file(p)[:12]
        'ba7816bf8f01'
    """
    h = hashlib.sha256()
    with open(path, "rb") as f:
        while True:
            block = f.read(chunk)
            if not block:
                break
            h.update(block)
    return h.hexdigest()


def file_digests(root: str | os.PathLike) -> dict[str, str]:
    """``{relative posix path: sha256}`` of every file under ``root`` except the manifest, sorted."""
    root = Path(root)
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and p.name != MANIFEST:
            out[p.relative_to(root).as_posix()] = sha256_file(p)
    return out


def read_manifest(root: str | os.PathLike) -> dict:
    """Read and sanity-check ``root/manifest.json`` (ManifestError when it is not a dataset)."""
    root = Path(root)
    path = root / MANIFEST
    if not path.is_file():
        raise ManifestError(f"{root} is not a torchrl_grmpn dataset: {MANIFEST} is missing")
    try:
        man = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ManifestError(f"{path} is not valid JSON: {err}") from err
    if not isinstance(man, dict) or man.get("format") != FORMAT:
        raise ManifestError(f"{path} is not a {FORMAT} manifest")
    if man.get("format_version") != FORMAT_VERSION:
        raise ManifestError(
            f"{path} has format_version {man.get('format_version')!r}; this library reads {FORMAT_VERSION}"
        )
    for key in ("generator", "params", "seed", "splits", "counts", "files"):
        if key not in man:
            raise ManifestError(f"{path} lacks the field {key!r}")
    return man


def verify(root: str | os.PathLike, man: dict | None = None) -> dict:
    """Check every file listed in the manifest against its sha256; return the manifest.

    Raises:
        ManifestError: naming the first missing, extra or modified file.
    """
    root = Path(root)
    man = read_manifest(root) if man is None else man
    listed = man["files"]
    present = {p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file() and p.name != MANIFEST}
    missing = sorted(set(listed) - present)
    if missing:
        raise ManifestError(f"dataset {root} is incomplete: {missing[0]} is listed in {MANIFEST} but missing")
    extra = sorted(present - set(listed))
    if extra:
        raise ManifestError(f"dataset {root} holds {extra[0]}, which {MANIFEST} does not list")
    for rel, digest in listed.items():
        got = sha256_file(root / rel)
        if got != digest:
            raise ManifestError(
                f"dataset {root} is corrupted: sha256 of {rel} is {got[:16]}..., {MANIFEST} says {digest[:16]}..."
            )
    return man
