"""The package's layers: every import points down, and no modules import each other in a circle.

The layer order is written once, in :data:`LAYERS`: each layer names the layers it may
import directly; what they may import it may import too (the closure). Every module's
imports are walked, function-local and relative ones included, so a lazy import cannot
hide an upward edge. Module paths written as strings (Gymnasium entry points, ``-m``
subprocesses, ``importlib``) must name modules that exist.
"""

from __future__ import annotations

import ast
import re
from functools import cache
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "neurocoach"

#: layer -> the layers it may import directly (the order: bottom first).
LAYERS: dict[str, tuple[str, ...]] = {
    "_validate": (),
    "_version": (),
    "_random": (),
    "_processes": (),
    "store": ("_validate", "_version", "_random"),
    "world": ("_validate", "_random"),
    "people": ("world",),
    "eeg": ("store",),
    "robot": ("people",),
    "learn": ("robot", "_processes"),
    # where a study's runs run (a local pool, Ray tasks): below every study
    "engine": ("store", "_processes"),
    "bci": ("eeg", "learn"),
    "report": ("bci",),
    "experiments.decode": ("report",),
    "experiments.seed000": ("report", "engine"),
    "experiments.seed001": ("experiments.decode", "engine"),
    "experiments.seed002": ("report", "engine"),
    "experiments.live": ("experiments.seed000", "experiments.seed001"),
    "experiments": ("experiments.decode", "experiments.seed000", "experiments.seed001",
                    "experiments.seed002", "experiments.live"),
    # the live session's screens: a view over experiments.live
    "ui": ("experiments.live",),
    "cli": ("experiments", "ui"),
    "__main__": ("cli",),
    # the root package: its version and the light registration of the Gymnasium ids
    "": ("_version", "world"),
}


@cache
def allowed(layer: str) -> frozenset[str]:
    """The layers ``layer`` may import: itself and the closure of its direct ones."""
    out = {layer}
    for below in LAYERS[layer]:
        out |= allowed(below)
    return frozenset(out)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


MODULES: dict[str, Path] = {module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def layer_of(module: str) -> str:
    """The layer a module belongs to: the longest key of LAYERS that prefixes it."""
    rest = module.removeprefix("neurocoach").removeprefix(".")
    best = ""
    for layer in LAYERS:
        if layer and (rest == layer or rest.startswith(layer + ".")) and len(layer) > len(best):
            best = layer
    if not best and rest:
        raise AssertionError(f"{module} belongs to no layer: add its package to LAYERS")
    return best


def imports_of(module: str) -> set[str]:
    """Every neurocoach module that ``module`` imports, anywhere in its body."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            names = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base
                     for a in node.names]
        else:
            continue
        for name in names:
            while name and name not in MODULES:
                name = name.rpartition(".")[0]
            if name.startswith("neurocoach") and name != module:
                found.add(name)
    return found


GRAPH = {module: imports_of(module) for module in MODULES}


def test_every_module_belongs_to_a_layer():
    assert {layer_of(m) for m in MODULES} <= set(LAYERS)


def test_the_layers_form_a_dag():
    for layer in LAYERS:
        for below in LAYERS[layer]:
            assert layer not in allowed(below), f"{layer} and {below} allow each other"


def test_no_import_points_up_a_layer():
    offenders = [
        f"{m} ({layer_of(m) or 'root'}) imports {t} ({layer_of(t) or 'root'})"
        for m, targets in GRAPH.items() for t in sorted(targets)
        if layer_of(t) not in allowed(layer_of(m))
        # a package's modules always run its __init__; importing the parents is no edge
        and not m.startswith(t + ".")
    ]
    assert offenders == []


def test_no_modules_import_each_other_in_a_circle():
    # Tarjan's strongly connected components over the module graph
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(GRAPH[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for module in sorted(GRAPH):
        if module not in index:
            visit(module)
    assert circles == []


_DOTTED = re.compile(r"^neurocoach(\.[A-Za-z_][A-Za-z_0-9]*)+(:[A-Za-z_][A-Za-z_0-9]*)?$")


def _module_strings():
    for module, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and _DOTTED.match(node.value):
                yield module, node.value


@pytest.mark.parametrize("module, text", sorted(set(_module_strings())))
def test_module_paths_written_as_strings_exist(module, text):
    target, _, attribute = text.partition(":")
    if target not in MODULES and not attribute:  # "package.module.Name": a dotted name
        target, _, attribute = target.rpartition(".")
    assert target in MODULES, f"{module} names {text!r}, which is no module"
    if attribute:
        source = MODULES[target].read_text()
        assert re.search(rf"^(class|def) {attribute}\b|^{attribute}\s*=", source, re.M), \
            f"{module} names {text!r}: {target} defines no {attribute}"


def test_the_graph_is_walked_through_function_local_imports():
    # the CLI imports its studies lazily (argument errors come before heavy imports)
    assert "neurocoach.experiments.seed000.study" in GRAPH["neurocoach.cli"]


def test_an_upward_import_would_be_caught():
    # the rules themselves: a world importing a learner, eeg importing the store's
    # caller (experiments), a circle between two folders
    assert "learn" not in allowed("world")
    assert "eeg" not in allowed("learn")
    assert "experiments" not in allowed("eeg")
    assert "robot" not in allowed("learn") or "learn" not in allowed("robot")
