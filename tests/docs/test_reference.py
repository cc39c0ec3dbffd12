"""Every public module of the package has a place in the API reference (docs/reference/*.rst)."""
from __future__ import annotations

import pathlib
import pkgutil
import re

import torchrl_grmpn

DOCS = pathlib.Path(__file__).resolve().parents[2] / "docs"
_AUTOMODULE = re.compile(r"^\.\. automodule:: (\S+)", re.M)


def documented_modules() -> set[str]:
    names = set()
    for page in (DOCS / "reference").glob("*.rst"):
        names |= set(_AUTOMODULE.findall(page.read_text()))
    return names


def public_modules() -> set[str]:
    """Every module and package under torchrl_grmpn whose dotted path has no ``_``-prefixed part."""
    found = {"torchrl_grmpn"}
    for info in pkgutil.walk_packages(torchrl_grmpn.__path__, prefix="torchrl_grmpn.", onerror=lambda name: None):
        if not any(part.startswith("_") for part in info.name.split(".")):
            found.add(info.name)
    return found


def test_every_public_module_is_in_the_reference():
    missing = sorted(public_modules() - documented_modules())
    assert not missing, f"add these modules to docs/reference/*.rst: {missing}"


def test_reference_names_only_real_modules():
    stale = sorted(documented_modules() - public_modules())
    assert not stale, f"docs/reference/*.rst documents modules that do not exist: {stale}"


def test_every_reference_page_is_in_the_toctree():
    index = (DOCS / "reference" / "index.rst").read_text()
    pages = {p.stem for p in (DOCS / "reference").glob("*.rst")} - {"index"}
    listed = set(re.findall(r"^   (\w+)\s*$", index, re.M))
    assert pages <= listed, f"pages missing from docs/reference/index.rst: {sorted(pages - listed)}"
