"""The package's import structure: no import circle, counting imports inside functions, and
every module importable alone in a fresh interpreter (so import-order bugs cannot hide
behind another test file's imports)."""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "lead1"


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imported(path: Path) -> set[str]:
    """The project's modules that ``path`` imports anywhere in its text (functions and
    ``TYPE_CHECKING`` blocks included): ``from a.b import c`` counts ``a.b.c`` where that is
    a module, else ``a.b``."""
    me = module_name(path)
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in MODULES)
        elif isinstance(node, ast.ImportFrom) and node.module:
            base = node.module
            if node.level:                      # relative imports
                pkg = me.split(".")[: len(me.split(".")) - node.level + (path.name == "__init__.py")]
                base = ".".join(pkg + [node.module])
            for a in node.names:
                sub = f"{base}.{a.name}"
                if sub in MODULES:
                    out.add(sub)
                elif base in MODULES:
                    out.add(base)
    out.discard(me)
    return out


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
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
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_package_has_modules_in_packages():
    assert {"lead1.envs", "lead1.model", "lead1.runs", "lead1.cli", "lead1.agents"} <= set(MODULES)
    flat = [m for m in MODULES if m.count(".") == 1 and MODULES[m].name != "__init__.py"]
    assert sorted(flat) == ["lead1.errors", "lead1.inputs", "lead1.outputs"], flat


def test_no_import_circle():
    graph = {m: imported(p) for m, p in MODULES.items()}
    assert circles(graph) == []


def test_the_circle_check_finds_a_circle():
    """The check itself: a circle hidden inside a function is found."""
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    src = "def f():\n    from lead1.envs.minigrid import MiniGridAdapter\n"
    tree = ast.parse(src)
    names = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert names == {"lead1.envs.minigrid"}


@pytest.mark.parametrize("module", sorted(m for m in MODULES if not m.endswith("__main__")))
def test_module_imports_alone(module):
    proc = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True,
                          text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
