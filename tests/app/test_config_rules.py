"""Every ``<name>=<value> is invalid: ...`` error of the package is made by ``mbnav.config``'s
``fail`` / ``invalid``: no module outside ``mbnav/config/`` spells the phrase in a ValueError of
its own. The walk reads the source with ``ast`` (nothing is imported)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import mbnav

PACKAGE = Path(mbnav.__file__).resolve().parent
PHRASE = "is invalid"


def _text(node: ast.AST) -> str:
    """The literal text in ``node`` and below (string constants, f-string parts), in order."""
    return "".join(n.value for n in ast.walk(node)
                   if isinstance(n, ast.Constant) and isinstance(n.value, str))


def _assigned(scope: ast.AST, name: str) -> list[ast.AST]:
    """The values assigned to ``name`` anywhere in ``scope`` (``msg = f"..."``, ``msg += ...``)."""
    out = []
    for n in ast.walk(scope):
        if isinstance(n, ast.Assign) and any(isinstance(t, ast.Name) and t.id == name
                                             for t in n.targets):
            out.append(n.value)
        elif isinstance(n, (ast.AugAssign, ast.AnnAssign)) and isinstance(n.target, ast.Name) \
                and n.target.id == name and n.value is not None:
            out.append(n.value)
    return out


def _is_value_error(func: ast.AST) -> bool:
    return (isinstance(func, ast.Name) and func.id == "ValueError") or \
        (isinstance(func, ast.Attribute) and func.attr == "ValueError")


def hand_built(source: str, filename: str = "<string>") -> list[int]:
    """Lines of ``ValueError(...)`` calls whose message spells ``is invalid`` by hand: in the
    call's own arguments, or in what the enclosing function (or module) assigns to a name the
    call passes."""
    tree = ast.parse(source, filename)
    scopes: dict[ast.AST, ast.AST] = {}
    for scope in ast.walk(tree):
        if isinstance(scope, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            for n in ast.walk(scope):
                scopes[n] = scope            # the innermost scope wins: walked later
    lines = []
    for node in ast.walk(tree):
        if not (isinstance(node, ast.Call) and _is_value_error(node.func)):
            continue
        args = [*node.args, *(k.value for k in node.keywords)]
        text = "".join(_text(a) for a in args)
        for a in args:
            if isinstance(a, ast.Name):
                text += "".join(_text(v) for v in _assigned(scopes[node], a.id))
        if PHRASE in text:
            lines.append(node.lineno)
    return sorted(lines)


def offenders(root: Path = PACKAGE) -> list[str]:
    """``path:line`` of every hand-built message under ``root`` outside ``mbnav/config/``."""
    out = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent)
        if rel.parts[:2] == ("mbnav", "config"):
            continue
        out += [f"{rel}:{line}" for line in hand_built(path.read_text(), str(path))]
    return out


@pytest.mark.parametrize("source,lines", [
    ('raise ValueError(f"x={x} is invalid: must be > 0")', [1]),
    ('raise ValueError("data is " "invalid: must hold a header")', [1]),
    ('raise builtins.ValueError(f"{name}={v!r} is invalid: " + allowed)', [1]),
    ('def f(x):\n    msg = f"x={x} is invalid"\n    raise ValueError(msg) from None', [3]),
    ('def f(x):\n    m = "x="\n    m += f"{x} is invalid"\n    return ValueError(m)', [4]),
    ('raise fail("x", x, "> 0")', []),
    ('raise ValueError(f"x={x} must be > 0")', []),
    ('raise TypeError(f"x={x} is invalid")', []),
    ('if " is invalid: " in msg:\n    raise ValueError(msg)', []),
])
def test_the_walk_finds_hand_built_messages(source, lines):
    assert hand_built(source) == lines


def test_the_walk_reads_every_module():
    files = [p for p in PACKAGE.rglob("*.py") if "config" not in p.relative_to(PACKAGE).parts]
    assert len(files) > 50 and (PACKAGE / "sim" / "simulation.py") in files


def test_every_invalid_message_goes_through_the_config_helpers():
    """``raise fail(name, value, allowed)`` / ``invalid(name, value, reason)`` (mbnav.config),
    never ``ValueError(f"{name}={value} is invalid: ...")``."""
    bad = offenders()
    assert not bad, (f"{len(bad)} hand-built 'is invalid' ValueError(s); raise them through "
                     f"mbnav.config.fail / invalid instead: " + ", ".join(bad))
