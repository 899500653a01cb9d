"""The package's one atomic write, strict JSON, and stale-temporary cleanup (numpy only).

Every file is written to a unique temporary name in its own folder,
``.<name>.<pid>.<random>.tmp``, flushed, fsynced and moved into place with ``os.replace``,
which is atomic on POSIX: a reader (or a rerun after SIGKILL) sees either the old file or the
complete new one, and two processes writing the same file never share a temporary.

JSON is strict (RFC 8259): ``NaN`` and ``Infinity`` are refused when writing
(``allow_nan=False``) and when reading, so a file written here parses with any JSON parser.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_json(d / "a.json", {"x": np.float32(1.5)}); read_json(d / "a.json")
{'x': 1.5}
>>> atomic_write_json(d / "b.json", {"x": float("nan")})
Traceback (most recent call last):
ValueError: Out of range float values are not JSON compliant...
"""

from __future__ import annotations

import io
import json
import os
import secrets
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mbnav.config import fail


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    if isinstance(x, Path):
        return str(x)
    raise TypeError(f"{type(x).__name__} is not JSON serialisable")


def dumps(obj: Any, indent: int | None = None) -> str:
    """Strict JSON text of ``obj`` (numpy scalars and arrays, paths allowed; NaN/inf refused)."""
    return json.dumps(obj, indent=indent, default=_jsonable, allow_nan=False)


def _no_constant(name: str):
    raise ValueError(f"{name} is not strict JSON")


def loads(text: str | bytes) -> Any:
    """Parse strict JSON: ``NaN``, ``Infinity`` and ``-Infinity`` raise ValueError."""
    return json.loads(text, parse_constant=_no_constant)


def read_json(path: str | os.PathLike) -> Any:
    return loads(Path(path).read_text())


def temporary_name(path: Path) -> Path:
    """A fresh temporary name beside ``path``: ``.<name>.<pid>.<random>.tmp``."""
    return path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path``: a unique temporary file in the same folder, ``os.replace``."""
    path = Path(path)
    tmp = temporary_name(path)
    try:
        with open(tmp, "xb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def atomic_write_json(path: str | os.PathLike, obj: Any) -> None:
    """Strict JSON (indented), written atomically."""
    atomic_write_bytes(path, (dumps(obj, indent=1) + "\n").encode())


def atomic_save_npz(path: str | os.PathLike, arrays: Mapping[str, np.ndarray],
                    compressed: bool = True) -> None:
    """``np.savez[_compressed]`` of ``arrays``, written atomically."""
    buf = io.BytesIO()
    save = np.savez_compressed if compressed else np.savez
    save(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    atomic_write_bytes(path, buf.getvalue())


def load_npz(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Every array of an ``.npz``, read in full, so a corrupt member fails here (CRC, zlib).

    Raises ValueError naming the file on any damage (truncated, flipped bytes, not a zip).
    """
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise
    except Exception as err:   # zipfile.BadZipFile, zlib.error, EOFError, ValueError, OSError
        raise fail("file", repr(str(path)), f"a whole .npz, it is corrupt "
                   f"({type(err).__name__}: {err})", as_typed=True) from None


def _alive(pid: int) -> bool:
    """Whether process ``pid`` exists. On Windows ``os.kill`` would end it, so there every
    process counts as alive (a stale temporary stays: harmless, its name is unique)."""
    if os.name == "nt":
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:     # exists, another user's
        return True
    return True


def remove_stale_temporaries(folder: str | os.PathLike) -> list[Path]:
    """Delete the ``.*.<pid>.<random>.tmp`` files in ``folder`` whose writer is no longer alive
    (killed mid-write); a live process's in-flight temporary is left alone. Returns the removed."""
    removed = []
    for tmp in Path(folder).glob(".*.tmp"):
        parts = tmp.name.split(".")
        pid = int(parts[-3]) if len(parts) >= 4 and parts[-3].isdigit() else None
        if pid is not None and pid != os.getpid() and _alive(pid):
            continue
        if pid == os.getpid():
            continue
        tmp.unlink(missing_ok=True)
        removed.append(tmp)
    return removed
