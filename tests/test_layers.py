"""The host's rooms (host/README.md): subpackages in layers that import only
downward, no import cycle in host/ or sim/, at most 8 modules at brickrl's
top, and every subpackage saying what lives there and what it may import.

Read from the source (ast), every import counted: function-level ones and
those under TYPE_CHECKING too, since a cycle there is still a knot for a
reader."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from brickrl.paths import ROOT

# bottom first; a module may import its own package's modules and any of a lower rank
RANKS = {
    "brickrl_sim": 0,
    "brickrl": 1,  # the few modules at the top: paths, run folders, --json output
    "brickrl.core": 2,
    "brickrl.protocol": 3,
    "brickrl.tasks": 4,
    "brickrl.primitives": 4,
    "brickrl.tables": 5,
    "brickrl.brick": 6,
    "brickrl.training": 7,
    "brickrl.cli": 8,
}
ENTRY = {"brickrl.__main__"}  # `python -m brickrl`: the CLI's door, above everything


def _modules() -> dict[str, Path]:
    out: dict[str, Path] = {}
    for base, name in ((ROOT / "host" / "brickrl", "brickrl"), (ROOT / "sim", "brickrl_sim")):
        for f in base.rglob("*.py"):
            parts = [name, *f.relative_to(base).with_suffix("").parts]
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(parts)] = f
    return out


MODULES = _modules()


def _is_package(mod: str) -> bool:
    return MODULES[mod].name == "__init__.py"


def _imports(mod: str) -> set[str]:
    """The project modules `mod` imports, resolved to modules (a name taken
    from a package is the submodule when there is one)."""
    tree = ast.parse(MODULES[mod].read_text())
    here = mod if _is_package(mod) else mod.rpartition(".")[0]
    found: set[str] = set()

    def add(name: str) -> None:
        while name and name not in MODULES:
            name = name.rpartition(".")[0]
        if name and name != mod:
            found.add(name)

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                add(a.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[: len(base) - (node.level - 1)]
                frm = ".".join(base + ([node.module] if node.module else []))
            else:
                frm = node.module or ""
            if not frm.startswith(("brickrl", "brickrl_sim")):
                continue
            for a in node.names:
                sub = f"{frm}.{a.name}"
                add(sub if sub in MODULES else frm)
    return found


GRAPH = {m: _imports(m) for m in MODULES}


def _room(mod: str) -> str:
    best = ""
    for r in RANKS:
        if (mod == r or mod.startswith(r + ".")) and len(r) > len(best):
            best = r
    return best


def test_every_module_sits_in_a_room_of_the_layers() -> None:
    assert all(_room(m) for m in MODULES), [m for m in MODULES if not _room(m)]
    subpackages = {m for m in MODULES if _is_package(m) and m.count(".") == 1 and m.startswith("brickrl.")}
    assert subpackages == {r for r in RANKS if r.count(".") == 1 and r.startswith("brickrl.")}, subpackages


def test_imports_only_go_down() -> None:
    wrong = []
    for mod, deps in GRAPH.items():
        if mod in ENTRY:
            continue
        for dep in deps:
            a, b = _room(mod), _room(dep)
            if a != b and RANKS[b] >= RANKS[a]:
                wrong.append(f"{mod} -> {dep}")
    assert not wrong, "imports that point up or sideways: " + ", ".join(sorted(wrong))


def test_no_import_cycles_in_host_or_sim() -> None:
    # Tarjan's strongly connected components
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    knots: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                knots.append(sorted(comp))

    for m in GRAPH:
        if m not in index:
            visit(m)
    assert not knots, f"import cycles: {knots}"


def test_the_package_top_holds_at_most_eight_modules() -> None:
    top = sorted(p.name for p in (ROOT / "host" / "brickrl").glob("*.py"))
    assert len(top) <= 8, top


@pytest.mark.parametrize("room", sorted(r for r in RANKS if r != "brickrl"))
def test_every_room_says_what_lives_there_and_what_it_may_import(room: str) -> None:
    doc = ast.get_docstring(ast.parse(MODULES[room].read_text())) or ""
    assert len(doc) > 60 and "may import" in doc.lower(), f"{room}'s docstring: {doc!r}"


def test_the_simulator_never_imports_the_host() -> None:
    # also a rank rule, said alone since a user brings brickrl_sim to their own learner
    bad = [
        f"{m} -> {d}"
        for m, deps in GRAPH.items()
        if m.startswith("brickrl_sim")
        for d in deps
        if not d.startswith("brickrl_sim")
    ]
    assert not bad, bad


def test_nothing_below_the_cli_sees_argparse() -> None:
    """The CLI turns arguments into typed settings (cli/settings.py); below
    it, no module imports argparse or takes a Namespace."""
    seen = []
    for mod, path in MODULES.items():
        if mod.startswith("brickrl.cli"):
            continue
        text = path.read_text()
        if "argparse" in text or "Namespace" in text:
            seen.append(mod)
    assert not seen, seen
