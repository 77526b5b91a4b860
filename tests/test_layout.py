"""The house rules of ``rtw/``: imports flow one way through the layers, no cycles, no module over 500
lines, and reading results does not load torch."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "rtw"

LAYERS: list[tuple[str, tuple[str, ...]]] = [
    ("base", ("rtw", "rtw.checks")),
    ("method", ("rtw.method",)),
    ("envs", ("rtw.envs",)),
    ("mppi", ("rtw.mppi",)),
    ("runs", ("rtw.runs",)),
    ("evaluation", ("rtw.evaluation",)),
    ("train", ("rtw.train",)),
    ("analysis", ("rtw.analysis",)),
    ("sweep", ("rtw.sweep",)),
    ("report", ("rtw.report",)),
    ("cli", ("rtw.notebooks", "rtw.cli", "rtw.__main__")),
]
"""The packages of ``rtw/``, lowest first: a module may import from its own package and the ones below,
never from above. A name stands for the module and, if it is a package, everything inside it (the longest
name wins). ``rtw`` itself (its ``__init__``, which exports :class:`rtw.RewardSpec`) is the package root
only. The method knows no task; the tasks know no planner, run or student; a run's files know no
evaluation; evaluation knows no training loop; nothing below the sweep knows a profile."""

MAX_TOP_LEVEL = 5
"""Modules directly in ``rtw/`` besides its packages (``__init__``, ``__main__``, ``checks``, ``notebooks``)."""

MAX_LINES = 500
OVERSIZE: dict[str, int] = {}
"""Modules allowed over :data:`MAX_LINES` for now, at most this long (none)."""


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def modules() -> dict[str, Path]:
    return {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports(path: Path, name: str) -> set[str]:
    """The ``rtw`` modules ``path`` imports, at any depth of the code (function-level imports count)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    known = modules()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1] + [base]).rstrip(".")
            for a in node.names:  # "from rtw import envs" imports rtw.envs; "from rtw.envs import make", rtw.envs
                found.add(f"{base}.{a.name}" if f"{base}.{a.name}" in known else base)
    return {m for m in found if m in known and m != name}


def layer_of(name: str) -> int:
    best, depth = None, -1
    for i, (_, members) in enumerate(LAYERS):
        for m in members:
            if (name == m or (m != "rtw" and name.startswith(m + "."))) and len(m) > depth:
                best, depth = i, len(m)
    assert best is not None, f"{name} is in no layer of tests/test_layout.py: place it"
    return best


def graph() -> dict[str, set[str]]:
    return {name: imports(path, name) for name, path in modules().items()}


def test_every_module_has_a_layer():
    for name in modules():
        layer_of(name)


ROOT_IMPORTS = {"rtw.envs.registration", "rtw.method.rewards"}
"""What ``rtw/__init__`` may import from above the base layer: the Gymnasium ids are registered on
``import rtw`` (string entry points; the registration module loads no task, torch nor PyBullet), and
``rtw.RewardSpec`` is the short public name the README shows."""


def test_imports_never_go_up_a_layer():
    up = [
        f"{a} ({LAYERS[layer_of(a)][0]}) imports {b} ({LAYERS[layer_of(b)][0]})"
        for a, targets in graph().items()
        for b in sorted(targets)
        if layer_of(b) > layer_of(a) and not (a == "rtw" and b in ROOT_IMPORTS)
    ]
    assert not up, "\n".join(up)


def test_no_import_cycles():
    g = graph()
    state: dict[str, int] = {}
    cycles: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(g[node]):
            if nxt.startswith(node + "."):  # a package importing its own modules is not a cycle
                continue
            if state.get(nxt) == 1:
                cycles.append([*path[path.index(nxt) :], nxt] if nxt in path else [node, nxt])
            elif nxt not in state:
                visit(nxt, [*path, nxt])
        state[node] = 2

    for name in sorted(g):
        if name not in state:
            visit(name, [name])
    assert not cycles, "\n".join(" -> ".join(c) for c in cycles)


def test_vehicle_models_know_nothing_of_the_envs():
    g = graph()
    models = {"rtw.envs.offroad.vehicle_casadi", "rtw.envs.offroad.vehicle_numpy"}
    for name in models:
        assert not {m for m in g[name] if m.startswith("rtw.envs") and m not in models}, name


def test_few_top_level_modules():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(top) <= MAX_TOP_LEVEL, f"rtw/ holds {len(top)} modules besides its packages: {top}"


@pytest.mark.parametrize("name", sorted(modules()))
def test_no_module_is_too_big(name):
    path = modules()[name]
    rel = str(path.relative_to(PACKAGE.parent))
    n = len(path.read_text().splitlines())
    assert n <= OVERSIZE.get(rel, MAX_LINES), f"{rel} has {n} lines (limit {OVERSIZE.get(rel, MAX_LINES)})"


TORCH_FREE = (
    "rtw.analysis.results",
    "rtw.analysis.teacher_signal",
    "rtw.analysis.calibration",
    "rtw.analysis.wrong_expert",
    "rtw.runs.config",
    "rtw.sweep.profiles",
    "rtw.runs.files",
    "rtw.envs",
    "rtw.checks",
    "rtw.report",
)
"""Modules that read configs, run folders and results: importing them must not load the training stack."""


@pytest.mark.parametrize("name", TORCH_FREE)
def test_reading_results_does_not_import_torch(name):
    code = f"import sys, {name}; print(sorted(m for m in ('torch', 'stable_baselines3') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", f"importing {name} loads {out.strip()}"
