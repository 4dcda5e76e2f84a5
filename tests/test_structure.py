"""The package's shape: layers, relative imports, no import cycles, module size.

The imports are read from the source (``ast``), lazy imports inside functions
included, so the checks see every arrow a reader would.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = {"package": "rotorcosim", "models": "rotorcosim.models", "fmus": "rotorcosim.fmus",
           "cosim": "rotorcosim.cosim", "optimization": "rotorcosim.optimization",
           "studies": "rotorcosim.studies"}
#: room -> the rooms it may import (DESIGN.md, "Layers")
ALLOWED = {
    "models": {"models"},
    "fmus": {"fmus", "models"},
    "cosim": {"cosim", "models", "fmus"},
    "optimization": {"optimization", "models", "fmus", "cosim"},
    "studies": {"studies", "optimization", "models", "fmus", "cosim", "package"},
    "package": set(),          # rotorcosim/__init__.py: the version, nothing of ours
    "entry": set(FOLDERS),     # rotorcosim/__main__.py: ``python -m rotorcosim``
}
for _room_name in ("fmus", "cosim", "optimization", "studies"):
    ALLOWED[_room_name].add("package")  # ``from .. import __version__``
MAX_LINES = 800


def _modules() -> dict[str, tuple[Path, bool]]:
    mods = {}
    for folder, dotted in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            rel = path.relative_to(ROOT / folder).with_suffix("").parts
            is_pkg = rel[-1] == "__init__"
            parts = dotted.split(".") + list(rel[:-1] if is_pkg else rel)
            mods[".".join(parts)] = (path, is_pkg)
    return mods


MODULES = _modules()


def _room(mod: str) -> str:
    parts = mod.split(".")
    if mod == "rotorcosim.__main__":
        return "entry"
    if len(parts) == 1:
        return "package"
    return {v.split(".")[-1]: k for k, v in FOLDERS.items()}.get(parts[1], "package")


def _imports(mod: str) -> list[tuple[int, str, bool]]:
    """(line, imported module, written absolutely) for every import of ``mod``."""
    path, is_pkg = MODULES[mod]
    pkg = mod if is_pkg else mod.rsplit(".", 1)[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if not (target == "rotorcosim" or target.startswith("rotorcosim.")):
                continue
            for alias in node.names:  # ``from . import sweep`` imports a module
                sub = f"{target}.{alias.name}"
                found.append((node.lineno, sub if sub in MODULES else target, not node.level))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "rotorcosim" or alias.name.startswith("rotorcosim."):
                    found.append((node.lineno, alias.name, True))
    return [(ln, t, a) for ln, t, a in found if t in MODULES]


GRAPH = {mod: _imports(mod) for mod in MODULES}


def test_imports_inside_the_package_are_relative():
    absolute = [f"{MODULES[m][0].relative_to(ROOT)}:{ln} imports {t}"
                for m, edges in GRAPH.items() for ln, t, a in edges if a]
    assert absolute == []


def test_rooms_import_only_what_the_layers_allow():
    leaks = [f"{MODULES[m][0].relative_to(ROOT)}:{ln} ({_room(m)}) imports {t} ({_room(t)})"
             for m, edges in GRAPH.items() for ln, t, _ in edges
             if _room(t) not in ALLOWED[_room(m)]]
    assert leaks == []


def _cycles() -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]
    edges = {m: sorted({t for _, t, _ in e if t != m})
             for m, e in GRAPH.items()}

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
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
                out.append(sorted(comp))

    for m in sorted(edges):
        if m not in index:
            visit(m)
    return out


def test_no_import_cycle_between_modules():
    assert _cycles() == []


@pytest.mark.parametrize("mod", sorted(MODULES))
def test_module_is_not_too_long(mod):
    n = len(MODULES[mod][0].read_text().splitlines())
    assert n <= MAX_LINES, f"{MODULES[mod][0].relative_to(ROOT)} has {n} lines"
