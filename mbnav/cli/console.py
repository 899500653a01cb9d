"""The command lines' shared parts, and the console scripts that need more than a module's ``main``.

``mbnav-run``, ``mbnav-report`` and ``mbnav-replay`` point straight at ``mbnav.run:cli``,
``mbnav.report:main`` and ``mbnav.replay:main``; ``mbnav-fitness`` at ``mbnav.cli.fitness:console``;
``python -m mbnav.<name>`` runs the same code.

:class:`Parser` is the argparse parser of ``mbnav-replay``, ``mbnav-fitness`` and
``python -m mbnav.diagnose``: ``--version`` prints ``mbnav <version>``, and every error is one
line ``<prog>: error: <option>=<value> is invalid: must be <allowed>``, exit status 2, with no
usage block. :func:`output_file` and :func:`output_folder` check that an output path can be
written before any work starts.

>>> p = Parser(prog="demo")
>>> _ = p.add_argument("--fps", type=float, help="frames per second")
>>> p.one_line("argument --fps: invalid float value: 'abc'")
'--fps=abc is invalid: must be a number'
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

from mbnav.config import fail, invalid


def mbnav_version() -> str:
    """The installed distribution's version (``importlib.metadata``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("mbnav")
    except PackageNotFoundError:          # a bare checkout on sys.path, not installed
        return "unknown (not installed)"


_KINDS = {"int": "an integer", "float": "a number"}


class Parser(argparse.ArgumentParser):
    """argparse with ``--version`` and errors in one line (no usage block, exit status 2)."""

    #: What argparse takes for a negative number, not an option: -1, -1.5, -.5, -1e300, -inf,
    #: -nan (its own pattern knows no exponent, inf or nan, and ``--fps -inf`` would read as a
    #: missing value).
    NEGATIVE = re.compile(r"^-(\d+\.?\d*(e[-+]?\d+)?|\.\d+(e[-+]?\d+)?|inf(inity)?|nan)$", re.I)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = self.NEGATIVE
        self.add_argument("--version", action="version", version=f"mbnav {mbnav_version()}",
                          help="print the mbnav version and exit")

    def one_line(self, message: str) -> str:
        """argparse's own messages in the project's form where they name a value."""
        message = " ".join(message.split())
        m = re.fullmatch(r"argument (\S+?)(?:/\S+)?: invalid (\w+) value: '(.*)'", message)
        if m:
            return str(fail(m[1], m[3], _KINDS.get(m[2], m[2]), as_typed=True))
        m = re.fullmatch(r"argument (\S+?)(?:/\S+)?: invalid choice: '(.*)' \(choose from (.*)\)",
                         message)
        if m:
            return str(fail(m[1], m[2], f"one of {m[3]}", as_typed=True))
        m = re.fullmatch(r"argument (\S+?)(?:/\S+)?: expected (.*)", message)
        if m:
            return str(invalid(m[1], "(nothing)", f"must be followed by {m[2]}", as_typed=True))
        m = re.fullmatch(r"the following arguments are required: (.*)", message)
        if m:
            return str(fail(m[1], "(missing)", "given", as_typed=True))
        m = re.fullmatch(r"unrecognized arguments: (.*)", message)
        if m:
            return f"{m[1]} is invalid: must be an option of {self.prog} (see --help)"
        return message

    def error(self, message: str):
        print(f"{self.prog}: error: {self.one_line(message)}", file=sys.stderr)
        raise SystemExit(2)


def _bad_path(option: str, path, allowed: str) -> ValueError:
    return fail(option, path, allowed, as_typed=True)


def _writable_ancestor(option: str, path: Path, what: str) -> None:
    """The nearest existing folder above ``path`` must be a folder this process can write in."""
    parent = path.parent
    while not parent.exists():
        if parent.is_symlink() or parent == parent.parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise _bad_path(option, path, f"{what} that exists or can be created "
                        f"({parent} is not a folder)")
    _probe(option, path, parent, what)


def _probe(option: str, path, folder: Path, what: str) -> None:
    """Create and remove a file in ``folder``: the one sure test that it can be written (a
    permission bit says nothing to root, nor about a read-only file system)."""
    import tempfile

    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".mbnav-probe-"):
            pass
    except OSError as err:
        raise _bad_path(option, path, f"{what} that can be written ({folder}: "
                        f"{err.strerror or err})") from None


def output_file(option: str, path: str | os.PathLike, suffixes: tuple[str, ...]) -> Path:
    """``path`` if it can be written as a new or replaced file ending in one of ``suffixes``."""
    p = Path(path)
    if not str(path) or p.suffix.lower() not in suffixes or not p.stem:
        raise _bad_path(option, path, f"a file name ending in {', '.join(suffixes)}")
    if p.is_dir():
        raise _bad_path(option, path, "a file, not a folder")
    if p.exists():
        if not p.is_file():
            raise _bad_path(option, path, "a regular file (it is a device, pipe or socket)")
        _probe(option, path, p.parent, "a file in a folder")
        return p
    _writable_ancestor(option, p, "a file in a folder")
    return p


def output_folder(option: str, path: str | os.PathLike) -> Path:
    """``path`` if it is a writable folder or one that can be created."""
    p = Path(path)
    if not str(path):
        raise _bad_path(option, "''", "a folder name")
    if p.exists():
        if not p.is_dir():
            raise _bad_path(option, path, "a folder (it is a file)")
        _probe(option, path, p, "a folder")
        return p
    _writable_ancestor(option, p, "a folder")
    return p
