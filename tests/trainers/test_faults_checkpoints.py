"""Fault injection on model files: a save that fails half-way, flipped bytes, truncation, another class.

Every damaged file must give a ``CheckpointError`` (a ``ValueError``) that names the file; a flipped
byte that no check sees must be one that carries no content (the file then loads exactly as written).
"""
from __future__ import annotations

import errno
import io
import zipfile

import pytest
import torch
from hypothesis import given
from hypothesis import strategies as st

import torchrl_grmpn as tg
from torchrl_grmpn.pretrained import PRETRAINED_DIR
from torchrl_grmpn import checkpoints
from torchrl_grmpn.checkpoints import CheckpointError, content_digest, load_model, read_model_file, save_model
from tests.fuzzing import fuzz_settings, runs

LINEAR = {"_target_": "torch.nn.Linear", "in_features": 3, "out_features": 2}
SHIPPED = PRETRAINED_DIR / "grmpn-gat-maze16.pt"


def _small(tmp_path, seed=0):
    torch.manual_seed(seed)
    net = torch.nn.Linear(3, 2)
    return save_model(tmp_path / "m.pt", net, LINEAR, {"acc": 0.5}), net


def _same_content(a: dict, b: dict) -> bool:
    return content_digest(a) == content_digest(b) and a["format"] == b["format"]


@pytest.mark.parametrize("existing", [False, True])
def test_a_save_that_fails_half_way_leaves_the_previous_file_or_none(tmp_path, monkeypatch, existing):
    path = tmp_path / "best.pt"
    old = torch.nn.Linear(3, 2)
    if existing:
        save_model(path, old, LINEAR)
    real_save = torch.save

    def half_save(obj, f, *a, **kw):  # the archive is written half-way, then the disk is full
        buf = io.BytesIO()
        real_save(obj, buf, *a, **kw)
        with open(f, "wb") as fh:
            fh.write(buf.getvalue()[: len(buf.getvalue()) // 2])
        raise OSError(errno.ENOSPC, "No space left on device (simulated)")

    monkeypatch.setattr(checkpoints.torch, "save", half_save)
    with pytest.raises(OSError, match="No space left"):
        save_model(path, torch.nn.Linear(3, 2), LINEAR)
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == (["best.pt"] if existing else [])
    if existing:
        assert torch.equal(load_model(path).weight, old.weight)


def test_the_issue_cases_on_a_shipped_checkpoint(tmp_path):
    data = SHIPPED.read_bytes()
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0xFF
    (tmp_path / "flipped.pt").write_bytes(bytes(flipped))
    with pytest.raises(CheckpointError, match=r"flipped\.pt' is damaged"):
        load_model(tmp_path / "flipped.pt")
    (tmp_path / "truncated.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match=r"truncated\.pt' is damaged or truncated"):
        load_model(tmp_path / "truncated.pt")
    (tmp_path / "empty.pt").write_bytes(b"")
    with pytest.raises(CheckpointError, match="empty.pt"):
        load_model(tmp_path / "empty.pt")


def test_every_single_byte_flip_is_refused_or_changes_nothing(tmp_path):
    """Exhaustive over a small model file: no flipped byte loads as different content."""
    path, _ = _small(tmp_path)
    data = path.read_bytes()
    ref = read_model_file(path)
    target = tmp_path / "flipped.pt"
    refused = 0
    for i in range(len(data)):
        b = bytearray(data)
        b[i] ^= 0x01
        target.write_bytes(bytes(b))
        try:
            got = read_model_file(target)
        except CheckpointError as err:
            assert "flipped.pt" in str(err)
            refused += 1
            continue
        assert _same_content(got, ref), f"flipping byte {i} changed the content and loaded"
    assert refused > len(data) // 2  # most bytes carry content; the rest is zip padding and metadata


@pytest.mark.parametrize("examples", runs(200))
def test_random_damage_to_shipped_checkpoints_is_refused_or_changes_nothing(tmp_path, examples):
    names = tg.list_pretrained()
    originals = {n: (PRETRAINED_DIR / f"{n}.pt").read_bytes() for n in names}
    refs = {n: read_model_file(PRETRAINED_DIR / f"{n}.pt") for n in names}
    target = tmp_path / "damaged.pt"

    @fuzz_settings(examples)
    @given(st.sampled_from(names), st.data())
    def prop(name, data):
        b = bytearray(originals[name])
        kind = data.draw(st.sampled_from(["flip", "truncate", "zero-run"]))
        if kind == "flip":
            i = data.draw(st.integers(0, len(b) - 1))
            b[i] ^= data.draw(st.integers(1, 255))
        elif kind == "truncate":
            b = b[: data.draw(st.integers(0, len(b) - 1))]
        else:
            i = data.draw(st.integers(0, len(b) - 1))
            b[i : i + data.draw(st.integers(1, 64))] = bytes(min(64, len(b) - i))[: len(b[i:i + 64])]
            if bytes(b) == originals[name]:
                return
        target.write_bytes(bytes(b))
        try:
            got = read_model_file(target)
        except CheckpointError as err:
            assert "damaged.pt" in str(err)
            return
        assert _same_content(got, refs[name]), (name, kind)

    prop()


def test_a_checkpoint_of_another_model_class_is_refused(tmp_path):
    """Weights of a GVIN under a GrMPN config, and a GrMPN file loaded where a GVIN is expected."""
    gvin = tg.modules.GVIN(steps=2)
    spec = read_model_file(SHIPPED)["model"]
    save_model(tmp_path / "mixed.pt", gvin, spec)
    with pytest.raises(CheckpointError, match=r"mixed\.pt'.*do not fit the GrMPN"):
        load_model(tmp_path / "mixed.pt")
    with pytest.raises(CheckpointError, match=r"holds a GrMPN .*expected GVIN"):
        load_model(SHIPPED, expected=tg.modules.GVIN)
    assert isinstance(load_model(SHIPPED, expected=tg.modules.GrMPN), tg.modules.GrMPN)
    with pytest.raises(CheckpointError, match="not a torchrl_grmpn model file"):
        torch.save({"weights": torch.zeros(2)}, tmp_path / "other.pt")
        load_model(tmp_path / "other.pt")


def test_every_shipped_checkpoint_carries_a_valid_checksum():
    for name in tg.list_pretrained():
        payload = read_model_file(PRETRAINED_DIR / f"{name}.pt")
        assert payload["format"] == checkpoints.FORMAT
        assert payload["checksum"] == content_digest(payload)
        with zipfile.ZipFile(PRETRAINED_DIR / f"{name}.pt") as zf:
            assert zf.testzip() is None
        assert not tg.load_pretrained(name).training


def test_format_1_files_without_a_checksum_still_load_and_upgrade(tmp_path):
    torch.manual_seed(0)
    net = torch.nn.Linear(3, 2)
    old = {"format": 1, "model": LINEAR, "state_dict": net.state_dict(), "meta": {}}
    torch.save(old, tmp_path / "v1.pt")
    assert torch.equal(load_model(tmp_path / "v1.pt").weight, net.weight)
    # the archive CRCs still guard a format-1 file
    data = bytearray((tmp_path / "v1.pt").read_bytes())
    with zipfile.ZipFile(tmp_path / "v1.pt") as zf:
        info = next(i for i in zf.infolist() if i.filename.endswith("data/0"))
    off = info.header_offset  # the member's bytes start after its local header (name and padding)
    start = (off + 30 + int.from_bytes(data[off + 26:off + 28], "little")
             + int.from_bytes(data[off + 28:off + 30], "little"))
    data[start + 1] ^= 0x10
    (tmp_path / "v1-flipped.pt").write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="CRC-32"):
        load_model(tmp_path / "v1-flipped.pt")
    checkpoints.upgrade_model_file(tmp_path / "v1.pt")
    new = read_model_file(tmp_path / "v1.pt")
    assert new["format"] == 2 and new["checksum"] == content_digest(new)
    assert torch.equal(load_model(tmp_path / "v1.pt").weight, net.weight)
    # a checksum that does not match the content is refused
    new["checksum"] = "sha256:" + "0" * 64
    torch.save(new, tmp_path / "wrong.pt")
    with pytest.raises(CheckpointError, match="content hashes to"):
        load_model(tmp_path / "wrong.pt")
