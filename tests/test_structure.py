"""The floor plan: imports only go down, baselines and agents stay side by side, no cycles.

Floors, bottom to top: ``wag_gym`` (task, modes, mechanics, sim, envs) -> ``wag_gym.evaluation``
(harness, policies, SB3 runs, configs) -> ``baselines`` | ``agents`` -> ``experiments``. Every
import is read from the source (module level and inside functions). ``python
tests/test_structure.py`` prints the imports between floors.
"""

from __future__ import annotations

import ast
import collections
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("wag_gym", "agents", "baselines", "experiments")
FLOOR = {"wag_gym": 1, "wag_gym.evaluation": 2, "baselines": 3, "agents": 3, "experiments": 4}


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
            out[name] = path
    return out


def _imports(path: Path, top_level_only: bool = False) -> set[str]:
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else ast.walk(tree)
    out = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names}
    return {m for m in out if m.split(".")[0] in PACKAGES}


def _room(module: str) -> str:
    return "wag_gym.evaluation" if module.startswith("wag_gym.evaluation") else module.split(".")[0]


def _edges(top_level_only: bool = False) -> list[tuple[str, str]]:
    modules = _modules()
    edges = []
    for name, path in modules.items():
        for target in _imports(path, top_level_only):
            while target not in modules and "." in target:
                target = target.rsplit(".", 1)[0]  # "pkg.mod.name" -> the module "pkg.mod"
            if target in modules and target != name:
                edges.append((name, target))
    return edges


def test_imports_only_go_down_and_baselines_agents_are_side_by_side():
    bad = [
        (a, b)
        for a, b in _edges()
        if FLOOR[_room(b)] > FLOOR[_room(a)]
        or (FLOOR[_room(a)] == 3 and _room(a) != _room(b) and FLOOR[_room(b)] == 3)
    ]
    assert not bad, f"upward or sideways imports: {bad}"


def test_no_import_cycles():
    graph = collections.defaultdict(set)
    for a, b in _edges():  # lazy imports too: a cycle broken by a local import is still one
        if not b.startswith(a + "."):  # a package importing its own submodules is not a cycle
            graph[a].add(b)
    state: dict[str, int] = {}
    cycles = []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append([*stack[stack.index(nxt) :], nxt] if nxt in stack else [node, nxt])
            elif nxt not in state:
                visit(nxt, [*stack, nxt])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    # wag_gym/__init__ re-exports its floor: a module inside it importing "wag_gym" is a package
    # import, not a cycle of modules
    cycles = [c for c in cycles if "wag_gym" not in c]
    assert not cycles, f"import cycles: {cycles}"


def test_the_test_would_see_an_upward_import(tmp_path, monkeypatch):
    """The floor check is not vacuous: an upward import in a floor-1 module is reported."""
    fake = tmp_path / "wag_gym"
    fake.mkdir()
    (fake / "bad.py").write_text("from experiments.benchmark import run\n")
    for pkg in PACKAGES[1:]:
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "__init__.py").write_text("")
    (tmp_path / "experiments" / "benchmark.py").write_text("")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    assert ("wag_gym.bad", "experiments.benchmark") in _edges()
    try:
        test_imports_only_go_down_and_baselines_agents_are_side_by_side()
    except AssertionError as exc:
        assert "wag_gym.bad" in str(exc)
    else:
        raise AssertionError("the upward import was not reported")


if __name__ == "__main__":
    counts = collections.Counter((_room(a), _room(b)) for a, b in _edges() if _room(a) != _room(b))
    for (a, b), n in sorted(counts.items(), key=lambda kv: (-FLOOR[kv[0][0]], kv[0])):
        print(f"floor {FLOOR[a]} {a:20s} -> floor {FLOOR[b]} {b:20s} {n:3d} imports")
