"""Layout facts of the package, read from its source with ``ast`` (every import, in-function ones included).

The floors come from the folder map that docs/design.md opens with (``floor  room  what lives there``):
a module may import from its own floor or below, never above.
"""
from __future__ import annotations

import ast
import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "torchrl_grmpn"
MAX_LINES = 450

#: in-function imports of optional (or platform) dependencies: loaded where the part that needs them runs
OPTIONAL = {"torch_geometric", "tensorboard", "wandb", "ompl", "fcntl", "yourdfpy", "pytorch_kinematics", "trimesh"}

#: in-function imports the project keeps on purpose, (file, imported module) -> why (none today)
ALLOWED_IN_FUNCTION: dict[tuple[str, str], str] = {}

#: deprecated re-exports kept at their old place; they import upwards by design
SHIMS = {"torchrl_grmpn.trainers.planning", "torchrl_grmpn.trainers.arm_planning"}


def _modules() -> dict[str, pathlib.Path]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


MODULES = _modules()


def _floors() -> dict[str, int]:
    """``{"torchrl_grmpn.graphs": 0, "torchrl_grmpn.data.atomic": 0, ...}`` from design.md's folder map."""
    text = (ROOT / "docs" / "design.md").read_text()
    block = text.split("## Folder map", 1)[1].split("```", 2)[1]
    floors = {}
    for line in block.splitlines():
        m = re.match(r"^(\d+)\s+(\S+)", line)
        if m:
            room = m.group(2).rstrip("/").removesuffix(".py").replace("/", ".")
            floors[f"torchrl_grmpn.{room}"] = int(m.group(1))
    assert floors, "docs/design.md: no folder map found"
    return floors


FLOORS = _floors()


def floor(module: str) -> int | None:
    """The floor of ``module``: that of the longest room of the map that holds it."""
    best = None
    for room, f in FLOORS.items():
        if (module == room or module.startswith(room + ".")) and (best is None or len(room) > len(best[0])):
            best = (room, f)
    return None if best is None else best[1]


def _room(module: str) -> str:
    return ".".join(module.split(".")[:2])


def _imports(module: str, path: pathlib.Path):
    """(node, imported module, names, inside a function) for every import statement of ``path``."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            inner = in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                for alias in child.names:
                    yield child, alias.name, [], in_function
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")[: len(package.split(".")) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module
                yield child, target, [a.name for a in child.names], in_function
            yield from visit(child, inner)

    yield from visit(tree, False)


def _targets(target: str, names: list[str]) -> list[str]:
    """The project modules an import reaches: ``from pkg import sub`` reaches ``pkg.sub`` when it is a module."""
    out = [target]
    out += [f"{target}.{n}" for n in names if f"{target}.{n}" in MODULES]
    return out


def test_every_module_has_a_floor():
    missing = [m for m in MODULES if m != "torchrl_grmpn" and floor(m) is None]
    assert not missing, f"add these rooms to the folder map of docs/design.md: {missing}"


def test_no_module_imports_a_higher_floor():
    bad = []
    for module, path in MODULES.items():
        if module == "torchrl_grmpn" or module in SHIMS:
            continue
        own = floor(module)
        for node, target, names, _ in _imports(module, path):
            for t in _targets(target, names):
                if not t.startswith("torchrl_grmpn.") or floor(t) is None:
                    continue
                if floor(t) > own:
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno} (floor {own}) imports {t} (floor {floor(t)})")
    assert not bad, "imports against the flow of docs/design.md:\n" + "\n".join(bad)


def test_no_private_name_is_imported_across_packages():
    bad = []
    for module, path in MODULES.items():
        for node, target, names, _ in _imports(module, path):
            if not target.startswith("torchrl_grmpn") or _room(target) == _room(module):
                continue
            private = [n for n in names if n.startswith("_") and n != "__version__"]
            private += [p for p in target.split(".") if p.startswith("_") and p not in ("__init__",)]
            if private:
                bad.append(f"{path.relative_to(ROOT)}:{node.lineno} imports {private} from {target}")
    assert not bad, "private names imported across packages:\n" + "\n".join(bad)


def test_no_file_is_longer_than_the_limit():
    long = {str(p.relative_to(ROOT)): n for p in MODULES.values() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"files over {MAX_LINES} lines: {long}"


def test_imports_sit_at_the_top_of_the_file():
    bad = []
    for module, path in MODULES.items():
        rel = str(path.relative_to(PACKAGE))
        for node, target, _, in_function in _imports(module, path):
            if not in_function or target.split(".")[0] in OPTIONAL or (rel, target) in ALLOWED_IN_FUNCTION:
                continue
            bad.append(f"{rel}:{node.lineno} imports {target} inside a function")
    assert not bad, "\n".join(bad)


def test_the_allow_list_holds_only_imports_that_are_there():
    found = {(str(p.relative_to(PACKAGE)), t) for m, p in MODULES.items() for _, t, _, inner in _imports(m, p) if inner}
    stale = set(ALLOWED_IN_FUNCTION) - found
    assert not stale, f"remove these from ALLOWED_IN_FUNCTION: {sorted(stale)}"


def test_the_layout_check_sees_an_upward_import(tmp_path):
    """The floor check is not vacuous: a module of graphs/ importing a trainer is caught."""
    path = tmp_path / "bad.py"
    path.write_text("def f():\n    from torchrl_grmpn.trainers import run\n")
    found = [(t, inner) for _, t, _, inner in _imports("torchrl_grmpn.graphs.bad", path)]
    assert found == [("torchrl_grmpn.trainers", True)]
    assert floor("torchrl_grmpn.trainers") > floor("torchrl_grmpn.graphs.bad")


def test_planning_is_where_the_documentation_says():
    from torchrl_grmpn.planning import plan, plan_arm_motion

    assert callable(plan) and callable(plan_arm_motion)


def test_the_old_planning_names_are_the_new_ones():
    import torchrl_grmpn.planning as new
    import torchrl_grmpn.trainers.arm_planning as old_arm
    import torchrl_grmpn.trainers.planning as old

    assert old.plan is new.plan and old.read_graph_file is new.read_graph_file and old.greedy_path is new.greedy_path
    assert old_arm.plan_arm_motion is new.plan_arm_motion and old_arm.format_arm_plan is new.format_arm_plan
