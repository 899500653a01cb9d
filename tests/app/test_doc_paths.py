"""Every file path and dotted ``mbnav.*`` name that the package's prose names exists.

Read (nothing of mbnav is imported): the docstrings and comments of ``mbnav/**/*.py`` and
``hydra_plugins/**/*.py``, the comments of ``conf/**/*.yaml``, ``README.md`` and ``docs/*.md``.
In them:

- a path under one of the repository's folders (``tests/app/test_run.py``, ``mbnav/sim/``,
  ``conf/route/*.yaml``, ``docs/results/paper_fig3``) must exist (a glob must match; a path in a
  docs page may also be relative to ``docs/``);
- a dotted name ``mbnav.a.b.c`` must name a module (``mbnav/a/b.py`` or ``mbnav/a/b/``) and,
  after the longest module prefix, a name that module defines or imports at its top level, then
  (one level further) a member of the class it names.

``python tests/app/test_doc_paths.py`` prints every stale reference.
"""

from __future__ import annotations

import ast
import io
import re
import tokenize
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
TOP = ("mbnav", "tests", "conf", "docs", "benchmarks", "notebooks", "hydra_plugins")
# A path: one of the folders above, then path characters; ends before punctuation that closes
# a sentence or a code span.
PATH = re.compile(r"(?<![\w./<-])((?:" + "|".join(TOP) + r")/[\w.*/-]*[\w*/])")
DOTTED = re.compile(r"(?<![\w./-])(mbnav(?:\.[A-Za-z_]\w*)+)")
# Names that look like paths or modules but are not in the source tree on purpose: `conf/` is
# installed as the package data folder mbnav.conf (mbnav/conf inside an installed package);
# mbnav/RouteFollowing-v0 is the Gymnasium environment's id; mbnav.models.ScanningMBON is the
# readout._target_ that result tables written before steering= hold (read by
# mbnav.analysis.readouts.LEGACY_SCAN).
NOT_IN_THE_TREE = {"mbnav.conf", "mbnav/conf", "mbnav/RouteFollowing-v0",
                   "mbnav.models.ScanningMBON"}
# Folders a docs page's paths may also be relative to: docs/ itself (links), and the own-model
# example's folder, whose conf/ the example's own files are named in.
DOCS_BASES = ("docs", "docs/examples")


def _python_prose(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every docstring and comment of a Python file."""
    source = path.read_text(encoding="utf-8")
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            out.append((tok.start[0], tok.string))
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                out.append((body[0].lineno, body[0].value.value))
    return out


def _yaml_comments(path: Path) -> list[tuple[int, str]]:
    out = []
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        # A '#' starts a comment at the line's start or after a space (not inside a value).
        m = re.search(r"(?:^|\s)#(.*)$", line)
        if m:
            out.append((i, m.group(1)))
    return out


def _markdown(path: Path) -> list[tuple[int, str]]:
    return list(enumerate(path.read_text(encoding="utf-8").splitlines(), 1))


@cache
def sources() -> tuple[tuple[Path, int, str], ...]:
    found = []
    for pkg in ("mbnav", "hydra_plugins"):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            found += [(path, line, text) for line, text in _python_prose(path)]
    for path in sorted((ROOT / "conf").rglob("*.yaml")):
        found += [(path, line, text) for line, text in _yaml_comments(path)]
    for path in [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md")):
        found += [(path, line, text) for line, text in _markdown(path)]
    return tuple(found)


def path_exists(ref: str, where: Path) -> bool:
    ref = ref.rstrip(".")
    if ref in NOT_IN_THE_TREE or ref.startswith(tuple(n + "/" for n in NOT_IN_THE_TREE)):
        return True
    bases = [ROOT] + ([ROOT / b for b in DOCS_BASES] if where.suffix == ".md" else [])
    for base in bases:
        if "*" in ref:
            if any(base.glob(ref.rstrip("/"))):
                return True
        elif (base / ref).exists():
            return True
    return False


@cache
def _module_names(module: str) -> tuple[frozenset[str], dict[str, frozenset[str]], bool] | None:
    """(top-level names, members of each top-level class, has a module ``__getattr__``) of
    ``module`` read from its source, or None if no such module exists."""
    parts = module.split(".")
    file = ROOT.joinpath(*parts).with_suffix(".py")
    if not file.exists():
        file = ROOT.joinpath(*parts, "__init__.py")
        if not file.exists():
            return None
    tree = ast.parse(file.read_text(encoding="utf-8"))
    names: set[str] = set()
    classes: dict[str, frozenset[str]] = {}

    def targets(node) -> set[str]:
        if isinstance(node, ast.Name):
            return {node.id}
        if isinstance(node, (ast.Tuple, ast.List)):
            return set().union(*(targets(e) for e in node.elts))
        return set()

    def top(stmts):
        for node in stmts:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                names.add(node.name)
            elif isinstance(node, ast.ClassDef):
                names.add(node.name)
                members = set()
                for item in node.body:
                    if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                        members.add(item.name)
                    elif isinstance(item, ast.Assign):
                        for t in item.targets:
                            members |= targets(t)
                    elif isinstance(item, ast.AnnAssign):
                        members |= targets(item.target)
                # Attributes set in methods (self.x = ...).
                for sub in ast.walk(node):
                    if isinstance(sub, (ast.Assign, ast.AnnAssign)):
                        for t in (sub.targets if isinstance(sub, ast.Assign) else [sub.target]):
                            if isinstance(t, ast.Attribute) and isinstance(t.value, ast.Name) \
                                    and t.value.id == "self":
                                members.add(t.attr)
                classes[node.name] = frozenset(members)
            elif isinstance(node, ast.Assign):
                for t in node.targets:
                    names.update(targets(t))
            elif isinstance(node, (ast.AnnAssign, ast.AugAssign)):
                names.update(targets(node.target))
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                for alias in node.names:
                    names.add(alias.asname or alias.name.split(".")[0])
            elif isinstance(node, (ast.If, ast.Try)):
                top(node.body)
                top(node.orelse)
                for h in getattr(node, "handlers", []):
                    top(h.body)
                top(getattr(node, "finalbody", []))

    top(tree.body)
    return frozenset(names), classes, "__getattr__" in names


def dotted_exists(ref: str) -> bool:
    if ref in NOT_IN_THE_TREE or ref.startswith(tuple(n + "." for n in NOT_IN_THE_TREE)):
        return True
    parts = ref.split(".")
    # The longest prefix that is a module.
    for i in range(len(parts), 0, -1):
        info = _module_names(".".join(parts[:i]))
        if info is not None:
            break
    else:
        return False
    rest = parts[i:]
    if not rest:
        return True
    names, classes, lazy = info
    if rest[0] not in names:
        # A file name written with its suffix (mbnav.sim.apartment.py) is not a dotted name.
        return lazy or (len(rest) == 1 and rest[0] in ("py", "md", "yaml"))
    if len(rest) >= 2 and rest[0] in classes:
        return rest[1] in classes[rest[0]]
    return True


def stale() -> list[str]:
    out = []
    for path, line, text in sources():
        rel = path.relative_to(ROOT)
        for pattern in (PATH, DOTTED):
            for m in pattern.finditer(text):
                ref = m.group(1)
                ok = path_exists(ref, path) if pattern is PATH else dotted_exists(ref.rstrip("."))
                if not ok:
                    out.append(f"{rel}:{line + text[:m.start()].count(chr(10))}: {ref}")
    return sorted(set(out), key=lambda s: (s.split(":")[0], int(s.split(":")[1]), s))


def test_the_scan_sees_references():
    # A scan that found nothing would pass: count what it reads and checks.
    texts = sources()
    refs = [r for _, _, t in texts for r in PATH.findall(t) + DOTTED.findall(t)]
    assert len(texts) > 1000 and len(refs) > 300
    assert path_exists("tests/app/test_layers.py", ROOT / "x.py")
    assert not path_exists("tests/test_layers.py", ROOT / "x.py")
    assert path_exists("conf/route/*.yaml", ROOT / "x.py")
    assert path_exists("results/paper_fig3", ROOT / "docs" / "x.md")  # relative to docs/
    assert dotted_exists("mbnav.sim.worlds.make_world") and dotted_exists("mbnav.sim.make_world")
    assert dotted_exists("mbnav.models.MushroomBody")  # re-exported by the package
    assert not dotted_exists("mbnav.sim.worlds.no_such_name")
    assert not dotted_exists("mbnav.no_such_module")
    assert dotted_exists("mbnav.sim.world.World.to_dict")
    assert not dotted_exists("mbnav.sim.world.World.no_such_method")


def test_every_named_path_and_module_exists():
    found = stale()
    assert not found, f"{len(found)} references to paths or names that do not exist:\n" + \
        "\n".join(found)


if __name__ == "__main__":
    print("\n".join(stale()))
