"""The layers of ARCHITECTURE.md hold: import-linter's contracts pass on the package, fail on a copy
with one deliberately upward import, and the module graph (imports inside functions included) has no
cycle, counted here independently of import-linter."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def _lint(python_dir: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(LINT), str(ROOT / ".importlinter"), "--no-cache"],
        cwd=python_dir,
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(python_dir), "PATH": "/usr/bin:/bin"},
    )


def test_contracts_hold():
    done = _lint(ROOT / "python")
    assert done.returncode == 0, done.stdout[-3000:]
    assert "0 broken" in done.stdout


def test_an_upward_import_breaks_the_layers(tmp_path):
    copy = tmp_path / "python"
    shutil.copytree(ROOT / "python", copy, ignore=shutil.ignore_patterns("*.so", "__pycache__"))
    geodesy = copy / "anisoterrain" / "_shared" / "geodesy.py"
    geodesy.write_text(geodesy.read_text() + "\n\ndef _upward():\n    from ..viz import plot\n\n    return plot\n")
    done = _lint(copy)
    assert done.returncode != 0
    assert "anisoterrain._shared is not allowed to import anisoterrain.viz" in done.stdout


def _cycles(graph) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found = []
    for root in sorted(graph.modules):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.find_modules_directly_imported_by(root))))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.find_modules_directly_imported_by(child)))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def test_no_import_cycles():
    import grimp

    graph = grimp.build_graph("anisoterrain", cache_dir=None)
    assert _cycles(graph) == []


def test_the_cycle_counter_sees_a_cycle():
    edges = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}

    class Graph:
        modules = frozenset(edges)

        def find_modules_directly_imported_by(self, module):
            return edges.get(module, set())

    assert _cycles(Graph()) == [["a", "b", "c"]]
