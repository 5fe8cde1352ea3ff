"""The layout of the installed tree: rooms, no import cycles, nothing imports the CLI.

Every module of every package in pyproject.toml's ``[tool.setuptools] packages`` (its
folder from ``package-dir``) is parsed with :mod:`ast`; every import counts, also those
inside functions and under ``if TYPE_CHECKING:``. The rooms (docs: the layout), lowest
first; a module may import only its own room and the rooms below it:

==  =====================================  ==============================================
0   ``whipple.errors``, ``whipple.jsonsafe``  foundation: imports nothing of the project
1   ``whipple.linear``                     the linear theory
2   ``whipple.design``                     Papadopoulos's design toolkit, every loader
3   ``whipple.nonlinear``                  the exact nonlinear bicycle
4   ``whipple.models``                     the MJCF model
5   ``whipple.sim``                        rollouts, logs
6   ``whipple.pictures``                   every plot (never imports compare)
7   ``whipple.compare``                    fits, comparisons, reports, sweeps
8   ``whipple`` (its ``__init__``...),     the public API table and the command line
    ``whipple.cli``
==  =====================================  ==============================================
"""

from __future__ import annotations

import ast
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Room of each dotted prefix (the longest prefix wins); ``whipple`` itself is the top.
ROOMS: dict[str, int] = {
    "whipple.errors": 0,
    "whipple.jsonsafe": 0,
    "whipple.linear": 1,
    "whipple.design": 2,
    "whipple.nonlinear": 3,
    "whipple.models": 4,
    "whipple.sim": 5,
    "whipple.pictures": 6,
    "whipple.compare": 7,
    "whipple.cli": 8,
    "whipple": 8,
}
#: The entry point of ``python -m whipple``: the one module outside whipple.cli that
#: may import it.
CLI_ENTRY = {"whipple.__main__"}


def _modules() -> dict[str, Path]:
    """Dotted name -> file of every module of the installed packages."""
    setup = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["tool"]["setuptools"]
    dirs: dict[str, str] = setup.get("package-dir", {})
    out: dict[str, Path] = {}
    for package in setup["packages"]:
        base = max((p for p in dirs if package == p or package.startswith(p + ".")), key=len)
        folder = ROOT / dirs[base] / Path(*package[len(base) :].split(".")[1:])
        for f in sorted(folder.glob("*.py")):
            out[package if f.stem == "__init__" else f"{package}.{f.stem}"] = f
    return out


MODULES = _modules()


def _package(name: str) -> str:
    return name if MODULES[name].name == "__init__.py" else name.rpartition(".")[0]


def _target(name: str) -> str | None:
    """The project module ``name`` is, or the package whose attribute it is."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(name: str) -> list[tuple[int, str]]:
    """(line, imported project module) of every import in module ``name``."""
    tree = ast.parse(MODULES[name].read_text("utf-8"), str(MODULES[name]))
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = _package(name).split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                base = f"{base}.{node.module}" if node.module else base
            else:
                base = node.module or ""
            # "from PKG import NAME": the submodule PKG.NAME where there is one.
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base for a in node.names
            ]
        else:
            continue
        for t in targets:
            found = _target(t) if t.startswith("whipple") else None
            if found is not None and found != name:
                out.append((node.lineno, found))
    return out


GRAPH = {name: _imports(name) for name in MODULES}


def room(name: str) -> int:
    """Room of a module (:data:`ROOMS`, the longest matching prefix)."""
    best = max((p for p in ROOMS if name == p or name.startswith(p + ".")), key=len)
    return ROOMS[best]


def _where(name: str, line: int) -> str:
    return f"{MODULES[name].relative_to(ROOT)}:{line}"


def test_the_tree_is_found():
    assert {"whipple.linear.parameters", "whipple.design.loading", "whipple.cli"} <= set(MODULES)
    assert all(room(m) in range(9) for m in MODULES)


def test_every_import_points_to_its_own_room_or_lower():
    bad = [
        f"{_where(m, line)}: {m} (room {room(m)}) imports {t} (room {room(t)})"
        for m, edges in GRAPH.items()
        for line, t in edges
        if room(t) > room(m)
    ]
    assert not bad, "imports against the room order:\n" + "\n".join(bad)


def _cycles() -> list[tuple[list[str], set[str]]]:
    """A shortest cycle of each strongly connected component of several modules (Tarjan).

    Returns
    -------
    list of (cycle, component)
        The cycle from the component's first module back to it, and all its modules.
    """
    succ = {m: sorted({t for _, t in edges}) for m, edges in GRAPH.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    comps: list[set[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in succ[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(comp)

    for m in sorted(succ):
        if m not in index:
            visit(m)
    out = []
    for comp in comps:  # a shortest way back to the start, inside the component
        start = min(comp)
        paths = {start: [start]}
        frontier = [start]
        cycle = None
        while frontier and cycle is None:
            nxt = []
            for v in frontier:
                for w in succ[v]:
                    if w == start:
                        cycle = [*paths[v], start]
                        break
                    if w in comp and w not in paths:
                        paths[w] = [*paths[v], w]
                        nxt.append(w)
                if cycle:
                    break
            frontier = nxt
        out.append((cycle or sorted(comp), comp))
    return out


def test_no_import_cycles():
    cycles = _cycles()
    lines = [f"{' -> '.join(c)} (component: {', '.join(sorted(m))})" for c, m in cycles]
    assert not cycles, "import cycles:\n" + "\n".join(lines)


def test_nothing_outside_the_cli_imports_it():
    bad = [
        f"{_where(m, line)}: {m} imports {t}"
        for m, edges in GRAPH.items()
        if not (m == "whipple.cli" or m.startswith("whipple.cli.")) and m not in CLI_ENTRY
        for line, t in edges
        if t == "whipple.cli" or t.startswith("whipple.cli.")
    ]
    assert not bad, "imports of the command line:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    ("source", "expected"),
    [
        ("from . import assemblies", "whipple.design.assemblies"),
        ("from .physical import load_design", "whipple.design.physical"),
        ("from ..linear.parameters import load", "whipple.linear.parameters"),
        ("from whipple.linear import parameters as P", "whipple.linear.parameters"),
        ("import whipple.design.steady as st", "whipple.design.steady"),
        ("from whipple.design import NOT_A_MODULE", "whipple.design"),
    ],
)
def test_imports_are_resolved(monkeypatch, tmp_path, source, expected):
    f = tmp_path / "probe.py"
    f.write_text(f"def g():\n    {source}\n")
    monkeypatch.setitem(MODULES, "whipple.design.probe", f)
    assert _imports("whipple.design.probe") == [(2, expected)]
