"""Fault injection on the files the library writes: datasets, the results file, concurrent writers.

A write that fails half-way (a simulated full disk) must leave the previous valid file or nothing, never
a file that loads; two processes generating into one directory must never leave a mixed dataset.
"""
from __future__ import annotations

import errno
import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import torchrl_grmpn as tg
from torchrl_grmpn.data import atomic, manifest, writer
from torchrl_grmpn.data.manifest import ManifestError


def _disk_full(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device (simulated)")


class _HalfWrites:
    """A file wrapper whose first ``write`` stores half of its bytes, then fails as a full disk does."""

    def __init__(self, f):
        self._f = f

    def write(self, data):
        self._f.write(data[: len(data) // 2])
        self._f.flush()
        _disk_full()

    def __getattr__(self, name):
        return getattr(self._f, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._f.close()


def _half_open(real_open):
    def fake(path, mode="r", *a, **kw):
        f = real_open(path, mode, *a, **kw)
        return _HalfWrites(f) if any(m in mode for m in "wa") else f
    return fake


def _leftovers(parent: Path, name: str) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name != name and not p.name.endswith(".lock"))


def _generate(out, **kw):
    return tg.data.generate("maze", out, splits={"train": 3, "test": 2}, size=6, progress=False, **kw)


@pytest.mark.parametrize("where", ["second split", "manifest"])
@pytest.mark.parametrize("existing", [False, True])
def test_a_disk_full_during_generation_leaves_the_old_dataset_or_nothing(tmp_path, monkeypatch, where, existing):
    out = tmp_path / "ds"
    if existing:
        _generate(out, seed=0)
        before = json.loads((out / manifest.MANIFEST).read_text())
    if where == "second split":
        real, calls = writer._write_split, []

        def failing(samples, N, Kk, prefix, chunk_size):
            calls.append(prefix)
            if len(calls) == 2:  # the first split is written whole, the second half-way
                real(samples[: max(1, len(samples) // 2)], N, Kk, prefix, chunk_size)
                _disk_full()
            return real(samples, N, Kk, prefix, chunk_size)

        monkeypatch.setattr(writer, "_write_split", failing)
    else:
        monkeypatch.setattr(atomic, "open", _half_open(open), raising=False)
    with pytest.raises(OSError, match="No space left"):
        _generate(out, seed=1, overwrite=True)
    monkeypatch.undo()
    assert _leftovers(tmp_path, "ds") == []  # no temporary directory or file is left behind
    if existing:
        ds = tg.data.load(out)  # every file still matches its sha256
        assert json.loads((out / manifest.MANIFEST).read_text()) == before and ds.manifest["seed"] == 0
    else:
        assert not out.exists()
        with pytest.raises((ManifestError, FileNotFoundError)):
            tg.data.load(out)


@pytest.mark.parametrize("fault", ["half write", "fsync"])
def test_a_failed_results_file_write_leaves_the_previous_file(tmp_path, monkeypatch, fault):
    from torchrl_grmpn.report.paper.merge import write_results  # the results file's writer

    path = tmp_path / "results.md"
    atomic.write_text_atomic(path, "# Results\n\nold, valid\n")
    if fault == "half write":
        monkeypatch.setattr(atomic, "open", _half_open(open), raising=False)
    else:
        monkeypatch.setattr(atomic.os, "fsync", _disk_full)
    with pytest.raises(OSError):
        atomic.write_json_atomic(tmp_path / "metrics.json", {"acc": 1.0})
    with pytest.raises(OSError):
        write_results(path, "table1", {}, root=str(tmp_path / "runs"))
    monkeypatch.undo()
    assert path.read_text() == "# Results\n\nold, valid\n"
    assert not (tmp_path / "metrics.json").exists()
    assert _leftovers(tmp_path, "results.md") == []


_RACER = textwrap.dedent("""
    import sys, time, json
    import torchrl_grmpn as tg
    out, seed, go = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    while time.time() < go:
        time.sleep(0.005)
    try:
        tg.data.generate("maze", out, num=60, size=8, seed=seed, progress=False, overwrite=sys.argv[4] == "1")
        print(json.dumps({"ok": True}))
    except FileExistsError as err:
        print(json.dumps({"ok": False, "error": str(err)}))
""")


def _race(out: Path, seeds, overwrite: bool):
    import time

    go = time.time() + 4.5  # both interpreters import torch first, then start together
    procs = [subprocess.Popen([sys.executable, "-c", _RACER, str(out), str(s), str(go), "1" if overwrite else "0"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for s in seeds]
    results = []
    for p in procs:
        stdout, stderr = p.communicate(timeout=300)
        assert p.returncode == 0, stderr[-2000:]
        results.append(json.loads(stdout.strip().splitlines()[-1]))
    return results


def _reference_digests(tmp_path: Path, seed: int) -> dict:
    ref = tg.data.generate("maze", tmp_path / f"ref{seed}", num=60, size=8, seed=seed, progress=False)
    return json.loads((ref / manifest.MANIFEST).read_text())["files"]


@pytest.mark.parametrize("overwrite", [False, pytest.param(True, marks=pytest.mark.slow)])
def test_two_processes_generating_into_one_directory_never_mix(tmp_path, overwrite):
    """Two writers at once: one whole dataset wins (byte-identical to a lone run), never a mixture."""
    out = tmp_path / "shared" / "ds"
    results = _race(out, seeds=[0, 1], overwrite=overwrite)
    ds = tg.data.load(out)  # manifest and every sha256 verified
    seed = ds.manifest["seed"]
    assert json.loads((out / manifest.MANIFEST).read_text())["files"] == _reference_digests(tmp_path, seed)
    if overwrite:
        assert all(r["ok"] for r in results)  # the later one replaced the earlier one whole
    else:
        # the later writer waits for the first, then finds a different dataset there and refuses
        assert sorted(r["ok"] for r in results) == [False, True]
        assert "exists and holds something else" in next(r["error"] for r in results if not r["ok"])
    assert _leftovers(out.parent, "ds") == []
