r"""Dataset writer: generate problems in worker processes, label them, store memmapped splits.

Item :math:`i` of split :math:`s` is drawn from its own generator

.. math::
    \text{rng}_{s,i,a} = \text{default\_rng}\big(\text{SeedSequence}([\text{seed}, h(s), i, a])\big),

where :math:`h(s)` is a fixed hash of the split name and :math:`a` the attempt (a train problem whose
structure hash equals one of another split is redrawn with :math:`a + 1`). Nothing depends on the
number of workers or on the order of the splits, so the same seed gives byte-identical files.

Layout of ``out/``: one memmapped TensorDict per split (``out/train``, ``out/val``, ...) holding the
design §3 keys, and ``manifest.json``, whose ``"keys"`` lists the entries stored (``"graph/x"``,
``"expert/cost"``, ... when the generator gives node features or a hidden cost). Everything is
written into a temporary sibling directory that is renamed to ``out`` after the manifest; a killed
run leaves only a ``.<name>.tmp-<pid>-*`` folder, which is not a dataset and is removed by the next run.
"""
from __future__ import annotations

import hashlib
import inspect
import json
import logging
import multiprocessing as mp
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping

import numpy as np
import torch

from torchrl_grmpn import __version__
from torchrl_grmpn.domains.registry import GraphSample, get_generator
from torchrl_grmpn.data.collate import DEMO_START, collate, sizes
from torchrl_grmpn.progress import progress_bar
from torchrl_grmpn.data.manifest import (
    FORMAT,
    FORMAT_VERSION,
    MANIFEST,
    ManifestError,
    file_digests,
    read_manifest,
    write_json_atomic,
)

__all__ = ["generate", "item_rng", "structure_hash"]

log = logging.getLogger(__name__)

_MAX_ATTEMPTS = 100


def _split_key(split: str) -> int:
    return int.from_bytes(hashlib.sha256(split.encode()).digest()[:4], "little")


def item_rng(seed: int, split: str, index: int, attempt: int = 0) -> np.random.Generator:
    """The generator of item ``index`` of ``split`` (independent of workers and split order).

    Examples:
        >>> int(item_rng(0, "train", 3).integers(1000)) == int(item_rng(0, "train", 3).integers(1000))
        True
    """
    return np.random.default_rng(np.random.SeedSequence([int(seed), _split_key(split), int(index), int(attempt)]))


def structure_hash(sample: GraphSample) -> str:
    """Hash of a problem's structure (the maze image when there is one, else positions and edges)."""
    h = hashlib.sha1()
    if "lattice_free" in sample.extra:
        free = np.ascontiguousarray(sample.extra["lattice_free"], dtype=bool)
        h.update(repr(free.shape).encode())
        h.update(free.tobytes())
    else:
        h.update(np.ascontiguousarray(sample.pos, dtype=np.float64).tobytes())
        h.update(np.ascontiguousarray(sample.edges, dtype=np.int64).tobytes())
    for extra in (sample.x, sample.expert_cost):  # hidden-cost grids share pos and edges: the map is here
        if extra is not None:
            h.update(np.ascontiguousarray(extra, dtype=np.float64).tobytes())
    return h.hexdigest()


def _make(task: tuple) -> tuple[GraphSample, int, int, str]:
    name, params, seed, split, index, attempt = task
    try:
        sample = get_generator(name)(item_rng(seed, split, index, attempt), **params)
    except (TypeError, ValueError) as err:  # name the call at the public boundary (also from a worker)
        cls = TypeError if isinstance(err, TypeError) else ValueError
        raise cls(f"generator {name!r} refused params {params} (split {split!r}, item {index}): {err}") from err
    if not isinstance(sample, GraphSample):
        raise TypeError(f"generator {name!r} returned {type(sample).__name__}, expected GraphSample")
    n, k = sizes(sample)
    return sample, n, k, structure_hash(sample)


def _run(tasks: list[tuple], workers: int, start_method: str | None, bar) -> list[tuple]:
    if workers <= 1 or len(tasks) < 2:
        out = []
        for t in tasks:
            out.append(_make(t))
            bar.update(1)
        return out
    method = start_method or ("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    ctx = mp.get_context(method)
    chunk = max(1, min(256, len(tasks) // (workers * 8)))
    out = []
    with ctx.Pool(workers) as pool:
        for r in pool.imap(_make, tasks, chunksize=chunk):
            out.append(r)
            bar.update(1)
    return out


def _check_params(params: Mapping[str, Any], name: str) -> dict:
    if not isinstance(params, Mapping):
        raise TypeError(f"{name} must be a mapping, got {type(params).__name__}")
    try:
        return json.loads(json.dumps(dict(params), sort_keys=True))
    except TypeError as err:
        raise TypeError(f"{name} must hold JSON values (numbers, strings, lists, dicts): {err}") from err


def _check_signature(generator: str, params: Mapping[str, Any], name: str) -> None:
    """Every parameter must be one the generator takes (TypeError listing those it does)."""
    fn = get_generator(generator)
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):  # pragma: no cover - a builtin without a signature
        return
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in sig.parameters.values()):
        return
    accepted = [p for p in list(sig.parameters)[1:]]  # the first is the rng
    unknown = sorted(set(params) - set(accepted))
    if unknown:
        raise TypeError(
            f"{name} names {unknown}, which generator {generator!r} does not take; its parameters are {accepted}"
        )


def _resolve_splits(splits, num) -> dict[str, int]:
    if (splits is None) == (num is None):
        raise ValueError("give exactly one of splits={'train': .., 'val': .., 'test': ..} or num=..")
    if num is not None:
        splits = {"train": num}
    if not isinstance(splits, Mapping) or not splits:
        raise TypeError(f"splits must be a non-empty mapping split name -> count, got {splits!r}")
    out = {}
    for s, n in splits.items():
        if not isinstance(s, str) or not s.isidentifier():
            raise ValueError(f"split names must be identifiers, got {s!r}")
        if not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 0:
            raise ValueError(f"splits[{s!r}] must be an int >= 0, got {n!r}")
        out[s] = int(n)
    if sum(out.values()) == 0:
        raise ValueError("splits hold no item at all")
    return out


@contextmanager
def _target_lock(out: Path) -> Iterator[None]:
    """An exclusive ``flock`` on ``.<name>.lock`` beside ``out`` (a no-op where ``fcntl`` is missing)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows: renames are still atomic, writers are not serialised
        yield
        return
    with open(out.parent / f".{out.name}.lock", "a+") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


def _clean_stale(parent: Path, name: str) -> None:
    for p in parent.glob(f".{name}.tmp-*"):
        try:
            pid = int(p.name.rsplit(".tmp-", 1)[1].split("-")[0])
        except (IndexError, ValueError):
            continue
        try:
            os.kill(pid, 0)
            alive = pid != os.getpid()
        except ProcessLookupError:
            alive = False
        except PermissionError:
            alive = True
        if not alive:
            log.info("removing %s left by an interrupted run", p)
            shutil.rmtree(p, ignore_errors=True)


def _write_split(samples: list[GraphSample], N: int, Kk: int, prefix: Path, chunk_size: int) -> list[str]:
    """Write one split; return the keys it holds (``"graph/pos"``, ``"expert/cost"``, ...).

    The store is shaped by the first chunk, so every chunk's ``("demo", "start")`` is padded (with -1)
    to the split's most demonstration starts, not the chunk's.
    """
    store = None
    S = max(len(s.demo_starts) for s in samples)
    for a in range(0, len(samples), chunk_size):
        td = collate(samples[a : a + chunk_size], N, Kk)
        starts = td.get(DEMO_START)
        if starts.shape[1] < S:
            td.set(DEMO_START, torch.nn.functional.pad(starts, (0, S - starts.shape[1]), value=-1))
        if store is None:
            store = td[:1].expand(len(samples)).memmap_like(prefix=str(prefix))
        store[a : a + len(td)] = td
    leaves = store.keys(include_nested=True, leaves_only=True)
    keys = sorted("/".join((k,) if isinstance(k, str) else k) for k in leaves)
    del store
    return keys


def generate(
    generator: str,
    out: str | os.PathLike,
    *,
    splits: Mapping[str, int] | None = None,
    num: int | None = None,
    seed: int = 0,
    workers: int = 1,
    split_params: Mapping[str, Mapping[str, Any]] | None = None,
    progress: bool = True,
    overwrite: bool = False,
    chunk_size: int = 2048,
    start_method: str | None = None,
    **params: Any,
) -> Path:
    """Generate a labelled, memmapped dataset of ``generator`` problems into ``out``.

    Args:
        generator: a registered generator name (``"maze"``, ``"gridworld"``, ``"irregular"``, ...).
        out: dataset directory (must not exist unless ``overwrite``; an identical finished dataset
            there is kept and returned).
        splits: ``{"train": n, "val": n, "test": n}`` (any identifier names); or ``num`` for a single
            ``"train"`` split.
        seed: base seed; each item is seeded by ``(seed, split, index)``.
        workers: generator processes (``fork`` where available; workers run numpy only).
        split_params: per-split overrides of ``params``, e.g. ``{"test": {"num_nodes": 100}}``.
        progress: show a progress bar (on a terminal only).
        chunk_size: graphs labelled per :func:`~torchrl_grmpn.graphs.with_expert` call (bounds memory).
        **params: generator keyword arguments (JSON values), e.g. ``size=16``.

    Returns:
        The dataset path; read it with :func:`torchrl_grmpn.data.load`.

    Examples:
        >>> import tempfile, torchrl_grmpn as tg
        >>> with tempfile.TemporaryDirectory() as d:
        ...     path = generate("maze", f"{d}/m", splits={"train": 3, "test": 2}, size=8, progress=False)
        ...     ds = tg.data.load(path)
        ...     len(ds.split("train")), ds.split("test")[0:2]["demo", "mask"].shape[0]
        (3, 2)
    """
    if not isinstance(generator, str):
        raise TypeError(f"generator must be a registered generator name (str), got {type(generator).__name__}")
    get_generator(generator)  # ValueError listing the known names
    counts = _resolve_splits(splits, num)
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, (bool, np.bool_)) or seed < 0:
        raise ValueError(f"seed must be an int >= 0, got {seed!r}")
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers must be an int >= 1, got {workers!r}")
    if not isinstance(chunk_size, int) or isinstance(chunk_size, bool) or chunk_size < 1:
        raise ValueError(f"chunk_size must be an int >= 1, got {chunk_size!r}")
    base = _check_params(params, "params")
    overrides = _check_params(split_params or {}, "split_params")
    unknown = set(overrides) - set(counts)
    if unknown:
        raise ValueError(f"split_params names splits {sorted(unknown)} that are not in splits {sorted(counts)}")
    per_split = {s: {**base, **_check_params(overrides.get(s, {}), f"split_params[{s!r}]")} for s in counts}
    _check_signature(generator, base, "params")
    for s in overrides:
        _check_signature(generator, overrides[s], f"split_params[{s!r}]")

    if not isinstance(out, (str, os.PathLike)) or str(out) == "":
        raise TypeError(f"out must be a dataset directory path (str or os.PathLike), got {out!r}")
    out = Path(out)
    config = {"generator": generator, "params": base, "split_params": overrides, "seed": int(seed), "counts": counts}
    out.parent.mkdir(parents=True, exist_ok=True)
    # one writer at a time per target: a second process generating into the same directory waits, then
    # finds the finished dataset (kept when it is the same, FileExistsError or a whole replacement if not)
    with _target_lock(out):
        return _generate_locked(out, config, counts, per_split, generator, seed, workers, start_method,
                                chunk_size, progress, overwrite)


def _generate_locked(out, config, counts, per_split, generator, seed, workers, start_method, chunk_size,
                     progress, overwrite) -> Path:
    if out.exists():
        try:
            man = read_manifest(out)
            same = all(man.get(k) == v for k, v in config.items())
        except ManifestError:
            same = False
        if same and not overwrite:
            log.info("%s already holds this dataset; keeping it", out)
            return out
        if not overwrite:
            raise FileExistsError(f"out={str(out)!r} exists and holds something else; "
                                  "pass overwrite=True to replace it")
    out.parent.mkdir(parents=True, exist_ok=True)
    _clean_stale(out.parent, out.name)
    tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-{os.getpid()}-"))
    try:
        total = sum(counts.values())
        bar = progress_bar(total=total, desc=f"generate {generator}", unit="graph", enabled=progress)
        tasks = [(generator, per_split[s], int(seed), s, i, 0) for s in counts for i in range(counts[s])]
        results = _run(tasks, workers, start_method, bar)
        by_split, at = {}, 0
        for s in counts:
            by_split[s] = results[at : at + counts[s]]
            at += counts[s]
        if "train" in by_split and len(by_split) > 1:
            _make_train_unique(by_split, per_split["train"], generator, int(seed), workers, start_method, bar)
        bar.close()
        split_info, stored = {}, set()
        for s, items in by_split.items():
            if not items:
                split_info[s] = {"count": 0, "num_nodes": 0, "num_slots": 0, "params": per_split[s]}
                continue
            N = max(r[1] for r in items)
            Kk = max(max(r[2] for r in items), 1)
            stored.update(_write_split([r[0] for r in items], N, Kk, tmp / s, chunk_size))
            split_info[s] = {"count": len(items), "num_nodes": int(N), "num_slots": int(Kk), "params": per_split[s]}
        manifest = {
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            **config,
            "splits": split_info,
            "keys": sorted(stored),
            "library": f"torchrl_grmpn {__version__}",
            "files": file_digests(tmp),
        }
        write_json_atomic(tmp / MANIFEST, manifest)
        if out.exists():
            trash = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.tmp-{os.getpid()}-old-"))
            os.replace(out, trash / "old")
            os.replace(tmp, out)
            shutil.rmtree(trash, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    log.info("wrote %s: %s", out, counts)
    return out


def _make_train_unique(by_split, params, generator, seed, workers, start_method, bar) -> None:
    seen = {r[3] for s, items in by_split.items() if s != "train" for r in items}
    train = by_split["train"]
    attempts = [0] * len(train)
    for _ in range(_MAX_ATTEMPTS):
        dup = [i for i, r in enumerate(train) if r[3] in seen]
        if not dup:
            return
        log.info("redrawing %d train problems that also occur in another split", len(dup))
        for i in dup:
            attempts[i] += 1
        redo = _run([(generator, params, seed, "train", i, attempts[i]) for i in dup], workers, start_method, _NoBar())
        for i, r in zip(dup, redo):
            train[i] = r
    raise RuntimeError(
        f"could not draw train problems distinct from the other splits in {_MAX_ATTEMPTS} attempts; "
        "the generator's parameters allow too few distinct problems"
    )


class _NoBar:
    def update(self, n: int) -> None:
        pass


def _iter_samples(generator: str, count: int, seed: int = 0, split: str = "train", **params) -> Iterable[GraphSample]:
    """The samples ``generate`` would draw for ``split`` (before train de-duplication); for tests and docs."""
    for i in range(count):
        yield _make((generator, params, seed, split, i, 0))[0]
