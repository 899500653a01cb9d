"""The package's layers, read from the source with ``ast`` (nothing of mbnav is imported).

Every module of ``mbnav/`` and ``hydra_plugins/`` is parsed; each of its imports of
``mbnav.*`` / ``hydra_plugins.*`` (absolute or relative, at module level or inside a function:
a deferred import is still a dependency; only ``if TYPE_CHECKING:`` blocks are exempt) is an
edge of the module graph. The tests fail on

- an import cycle between modules (a strongly connected component of more than one module),
- an import one layer may not make (``MAY_IMPORT``), or a third-party package a layer must not
  use (``MUST_NOT_USE``),
- a module that no layer claims (``LAYERS``: a new top-level module is placed there first),
- a private name (``_x``) imported from another module or read from one (``module._x``, on a
  module bound by an import), or a private module (``_x.py``) imported from outside its
  package.

``from p import n`` is an edge to the module ``p.n`` when that is a module, else to ``p``.
Imports through ``importlib.import_module(<variable>)`` are not seen.
"""

from __future__ import annotations

import ast
import sys
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("mbnav", "hydra_plugins")

# ---------------------------------------------------------------------------------------------
# The layer table, top to bottom:
#     cli, env -> measure -> experiment -> nav -> models, sim -> base;   analysis -> base
# Each layer is claimed by dotted module prefixes (the longest prefix wins:
# "mbnav.fitness.__main__" is a command although "mbnav.fitness" is a measurement).
LAYERS: dict[str, tuple[str, ...]] = {
    # The commands: Hydra's main and its callbacks, argparse commands, the python -m shims, the
    # sweeper plugin Hydra loads for `-m` (it calls the run command, so it is part of it).
    "cli": ("mbnav.cli", "mbnav.run", "mbnav.report", "mbnav.replay", "mbnav.diagnose",
            "mbnav.fitness.__main__", "hydra_plugins"),
    # The Gymnasium environment: a second front end beside the commands, on the library layer.
    "env": ("mbnav.env",),
    # Measurements that run models or the simulator for figures and tables, and the
    # world-fitness check: both use the library below, as the commands do.
    "measure": ("mbnav.measure", "mbnav.fitness"),
    # The library under the commands: compose and validate a config, build model/sim/route, run
    # a folder's trials.
    "experiment": ("mbnav.experiment", "mbnav.config.validation"),
    # The closed loop: vision, training, steering, routes, the trial.
    "nav": ("mbnav.nav",),
    # Tables and figures from result files.
    "analysis": ("mbnav.analysis",),
    # The mushroom-body models (torch).
    "models": ("mbnav.models",),
    # The PyBullet world, robot and camera.
    "sim": ("mbnav.sim",),
    # What everything may use: the package root (version, DEFAULT_WORLD), the config rules and
    # schema, atomic files, result rows and run folders, the theory, the process pool.
    # (mbnav.config.validation is not here: it checks a composed config against the worlds
    # and the models' constructors, so it sits with the library that builds them.)
    "base": ("mbnav", "mbnav.config", "mbnav.io", "mbnav.results", "mbnav.run_folder",
             "mbnav.theory", "mbnav.parallel"),
}

# Which layers each layer may import (its own always included).
MAY_IMPORT: dict[str, set[str]] = {
    # The commands sit on top: they may use every layer.
    "cli": {"env", "experiment", "measure", "nav", "analysis", "models", "sim", "base"},
    # The environment uses the library, never the commands.
    "env": {"experiment", "nav", "models", "sim", "base"},
    # Measurements build models and sims (through the library's builders where a config makes
    # them) and reuse the pure functions of analysis.
    "measure": {"experiment", "nav", "analysis", "models", "sim", "base"},
    # The library composes the closed loop from nav, models and sim, and summarises results.
    "experiment": {"nav", "analysis", "models", "sim", "base"},
    # The closed loop drives a model in a sim.
    "nav": {"models", "sim", "base"},
    # Analysis reads result files only.
    "analysis": {"base"},
    # The models know nothing of worlds, robots, trials or configs beyond the rules.
    "models": {"base"},
    # The simulator knows nothing of models or navigation.
    "sim": {"base"},
    # The bottom layer imports nothing above it.
    "base": set(),
}

# Third-party packages a layer must not import (the top-level name of the import).
MUST_NOT_USE: dict[str, set[str]] = {
    # Analysis reads files: no torch, no PyBullet, no Hydra.
    "analysis": {"torch", "pybullet", "hydra"},
    # Models are plain torch modules.
    "models": {"hydra", "pybullet"},
    # The simulator is PyBullet and numpy.
    "sim": {"torch", "hydra"},
    # The bottom layer is imported by models and analysis, so it carries none of them.
    "base": {"torch", "pybullet"},
}

# Pairs the cycle, layer and private-name rules leave alone, each with the reason. Keep empty.
ALLOWED: set[tuple[str, str]] = set()
# ---------------------------------------------------------------------------------------------


def _module_files() -> dict[str, Path]:
    files = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            if parts[-1] == "__init__":
                parts = parts[:-1]
            files[".".join(parts)] = path
    return files


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


class _Imports(ast.NodeVisitor):
    """Every import of a module's source outside ``if TYPE_CHECKING:`` blocks, with its line."""

    def __init__(self) -> None:
        self.found: list[tuple[int, ast.Import | ast.ImportFrom]] = []

    def visit_If(self, node: ast.If) -> None:
        if _is_type_checking(node.test):
            for child in node.orelse:
                self.visit(child)
            return
        self.generic_visit(node)

    def visit_Import(self, node: ast.Import) -> None:
        self.found.append((node.lineno, node))

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        self.found.append((node.lineno, node))


@cache
def _graph() -> tuple[dict, dict, dict, dict]:
    """(edges, third-party imports, private-name imports, file of each module).

    edges[m] = {target module: first line}; external[m] = {top-level package: line};
    private[m] = [(line, text)]."""
    files = _module_files()
    edges: dict[str, dict[str, int]] = {m: {} for m in files}
    external: dict[str, dict[str, int]] = {m: {} for m in files}
    private: dict[str, list[tuple[int, str]]] = {m: [] for m in files}

    def ours(name: str) -> bool:
        return name.split(".")[0] in PACKAGES

    def owner(name: str) -> str | None:
        """The module ``name`` is, or the innermost module that holds it."""
        while name and name not in files:
            name = name.rpartition(".")[0]
        return name or None

    for mod, path in files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        visitor = _Imports()
        visitor.visit(tree)
        aliases: dict[str, str] = {}  # local name -> the mbnav module it is bound to
        for line, node in visitor.found:
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if ours(alias.name):
                        target = owner(alias.name)
                        if target:
                            edges[mod].setdefault(target, line)
                        if alias.asname and alias.name in files:
                            aliases[alias.asname] = alias.name
                        _check_private_module(mod, alias.name, line, private)
                    else:
                        external[mod].setdefault(alias.name.split(".")[0], line)
                continue
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if not ours(source):
                external[mod].setdefault(source.split(".")[0], line)
                continue
            for alias in node.names:
                full = f"{source}.{alias.name}"
                target = full if full in files else owner(source)
                if target and target != mod:
                    edges[mod].setdefault(target, line)
                if full in files:
                    aliases[alias.asname or alias.name] = full
                    _check_private_module(mod, full, line, private)
                elif alias.name.startswith("_") and not alias.name.startswith("__"):
                    private[mod].append((line, f"from {source} import {alias.name}"))
            _check_private_module(mod, source, line, private)
        # module._name, on a module bound by an import above (other objects are not followed).
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id in aliases and aliases[node.value.id] != mod \
                    and node.attr.startswith("_") and not node.attr.startswith("__"):
                private[mod].append((node.lineno, f"{aliases[node.value.id]}.{node.attr}"))
    return edges, external, private, files


def _check_private_module(importer: str, target: str, line: int, private: dict) -> None:
    """A module ``_x`` (or anything inside it) is private to the package that holds it."""
    parts = target.split(".")
    for i, part in enumerate(parts):
        if part.startswith("_") and not part.startswith("__"):
            package = ".".join(parts[:i])
            if importer != package and not importer.startswith(package + "."):
                private[importer].append((line, f"import of {target} from outside {package}"))
            return


def layer_of(module: str) -> str | None:
    best, layer = -1, None
    for name, prefixes in LAYERS.items():
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > best:
                best, layer = len(prefix), name
    return layer


def cycles() -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), sorted."""
    edges = {m: [t for t in ts if (m, t) not in ALLOWED] for m, ts in _graph()[0].items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = [0]

    def strongconnect(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        for v in sorted(edges):
            if v not in index:
                strongconnect(v)
    finally:
        sys.setrecursionlimit(limit)
    return sorted(found)


def _cycle_path(component: list[str]) -> list[str]:
    """One concrete cycle through the component's first module (breadth-first)."""
    edges, members = _graph()[0], set(component)
    start = component[0]
    parents: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in sorted(edges[v]):
                if w not in members:
                    continue
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(parents[path[-1]])
                    return path[::-1] + [start]
                if w not in parents:
                    parents[w] = v
                    nxt.append(w)
        frontier = nxt
    return component


def layer_violations() -> list[str]:
    edges, external, _, files = _graph()
    out = []
    for mod in sorted(files):
        layer = layer_of(mod)
        if layer is None:
            continue
        for target, line in sorted(edges[mod].items()):
            other = layer_of(target)
            if other is None or other == layer or (mod, target) in ALLOWED:
                continue
            if other not in MAY_IMPORT[layer]:
                out.append(f"{files[mod].relative_to(ROOT)}:{line}: {mod} ({layer}) imports "
                           f"{target} ({other})")
        chains = _reach(mod)
        for package in sorted(MUST_NOT_USE.get(layer, ())):
            via = sorted((len(chains[m]), m) for m in chains if package in external[m])
            if via:
                chain = chains[via[0][1]]
                if len(chain) > 1 and layer_of(chain[1]) == layer:
                    continue  # reported at the module of its layer that the chain leaves from
                line = external[chain[-1]][package]
                out.append(f"{files[mod].relative_to(ROOT)}: {mod} ({layer}) imports {package}"
                           + (f" through {' -> '.join(chain[1:])}:{line}" if len(chain) > 1
                              else f" at line {line}"))
    return out


def _reach(mod: str) -> dict[str, list[str]]:
    """Every module that importing ``mod`` may run, with one chain of imports to it: its imports,
    deferred ones included, and the packages above each (their ``__init__`` runs first)."""
    edges, _, _, files = _graph()
    chains = {mod: [mod]}
    frontier = [mod]
    while frontier:
        nxt = []
        for v in frontier:
            targets = []
            for t in sorted(edges[v]):
                parts = t.split(".")
                targets += [".".join(parts[:i]) for i in range(1, len(parts))] + [t]
            for t in targets:
                if t in files and t not in chains:
                    chains[t] = chains[v] + [t]
                    nxt.append(t)
        frontier = nxt
    return chains


def private_imports() -> list[str]:
    _, _, private, files = _graph()
    return [f"{files[m].relative_to(ROOT)}:{line}: {m}: {text}"
            for m in sorted(private) for line, text in private[m] if (m, text) not in ALLOWED]


def test_the_walk_sees_the_package():
    edges, external, _, files = _graph()
    # A walk that found nothing would pass every rule: pin a few known edges down.
    assert len(files) > 80
    assert "mbnav.experiment.build" in files and "hydra_plugins.mbnav_sweeper" in files
    assert "mbnav.sim.simulation" in edges["mbnav.sim"]  # from package import: the module
    assert "mbnav.sim.world" in edges["mbnav.sim.worlds"]
    assert "torch" in external["mbnav.models.encoders"]
    assert any(t.startswith("mbnav.cli") for t in edges["hydra_plugins.mbnav_sweeper"])  # deferred


def test_every_module_has_a_layer():
    files = _graph()[3]
    assert [m for m in files if layer_of(m) is None] == []
    assert set(MAY_IMPORT) == set(LAYERS)
    assert set(MUST_NOT_USE) <= set(LAYERS)


def test_no_import_cycles():
    found = cycles()
    assert not found, "import cycles:\n" + "\n".join(
        " -> ".join(_cycle_path(c)) + f"   ({len(c)} modules: {', '.join(c)})" for c in found)


def test_imports_follow_the_layers():
    found = layer_violations()
    assert not found, "imports against the layers:\n" + "\n".join(found)


def test_no_private_names_of_other_modules():
    found = private_imports()
    assert not found, "private names imported from another module:\n" + "\n".join(found)


# The rules themselves, on small sources: each would pass silently if the walk were broken.
@pytest.fixture
def tree(tmp_path, monkeypatch):
    def make(sources: dict[str, str]):
        for rel, text in sources.items():
            path = tmp_path / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text)
        monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
        _graph.cache_clear()
        return _graph()

    yield make
    _graph.cache_clear()


def test_rules_on_a_small_tree(tree):
    tree({
        "mbnav/__init__.py": "",
        "mbnav/models/__init__.py": "from .encoders import FlyHash\n",
        "mbnav/models/encoders.py": ("import torch\n"
                                     "def f():\n    from mbnav.sim import Simulation\n"),
        "mbnav/sim/__init__.py": "from mbnav.sim.simulation import Simulation\n",
        "mbnav/sim/simulation.py": ("from typing import TYPE_CHECKING\n"
                                    "if TYPE_CHECKING:\n    import torch\n"
                                    "from mbnav.models.encoders import _helper\n"),
        "mbnav/nav/__init__.py": "from . import trial\n",
        "mbnav/nav/trial.py": ("from ..models import _private_module\n"
                               "from mbnav.sim import simulation as s\nx = s._cache\n"),
        "mbnav/models/_private_module.py": "",
        "hydra_plugins/mbnav_sweeper/__init__.py": "def f():\n    from mbnav.cli import run\n",
        "mbnav/cli/__init__.py": "",
        "mbnav/cli/run.py": "",
    })
    assert cycles() == [["mbnav.models.encoders", "mbnav.sim", "mbnav.sim.simulation"]]
    assert _cycle_path(cycles()[0])[0] == _cycle_path(cycles()[0])[-1]
    found = layer_violations()
    # models -> sim (a deferred import counts), sim -> models, and so sim reaches torch (the
    # direct import under TYPE_CHECKING is exempt; mbnav.sim reaches it through its own layer's
    # simulation, where it is reported); the plugin may call the command.
    assert [v.split(": ", 1)[1] for v in found] == [
        "mbnav.models.encoders (models) imports mbnav.sim (sim)",
        "mbnav.sim.simulation (sim) imports mbnav.models.encoders (models)",
        "mbnav.sim.simulation (sim) imports torch through mbnav.models.encoders:1"]
    assert [p.split(": ", 2)[2] for p in private_imports()] == [
        "import of mbnav.models._private_module from outside mbnav.models",
        "mbnav.sim.simulation._cache",
        "from mbnav.models.encoders import _helper"]
