"""One-line messages for bad command-line input to ``python -m mbnav.run``.

Hydra reports a composition error over several lines (option lists, search path, a hint about
HYDRA_FULL_ERROR). :func:`one_line` turns the exceptions that bad input raises into the
project's form ``<key>=<value> is invalid: must be <allowed>``:

- an unknown group option (``encoder=foo``)   → the options that exist;
- a value of the wrong type (``encoder.n_kc=abc``) → the type the schema wants;
- an unknown key (``encoder.foo=1``)          → the keys that exist;
- an output folder that cannot be created     → the folder and the OS's reason;
- a ValueError from :func:`mbnav.config.validate` or a model is already one line.
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from hydra.errors import MissingConfigException
from omegaconf.errors import ConfigAttributeError, ConfigKeyError, ValidationError

from mbnav.config.rules import invalid

_TYPES = {"Integer": "an integer", "Float": "a number", "Boolean": "true or false",
          "String": "a string"}


def _line(key: str, value, reason: str) -> str:
    """The message of :func:`mbnav.config.invalid` (the value as typed)."""
    return str(invalid(key, value, reason, as_typed=True))


def _first_line(text: object) -> str:
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    return lines[0] if lines else ""


def _given(key: str, argv: Sequence[str]) -> str | None:
    """The value the user typed for ``key`` (last ``key=value`` in argv), if any."""
    value = None
    for arg in argv:
        name, sep, val = arg.lstrip("+~").partition("=")
        if sep and name == key:
            value = val
    return value


def _missing_config(err: MissingConfigException) -> str:
    path = err.missing_cfg_file or ""
    group, _, name = path.rpartition("/")
    options = [o for o in (err.options or []) if not o.startswith("schema")]
    if not group:
        return _first_line(err)
    allowed = f"one of {', '.join(options)}" if options else f"a config file in conf/{group}/"
    return _line(group, name, f"must be {allowed}")


def _omegaconf(cause: Exception, argv: Sequence[str]) -> str:
    key = getattr(cause, "full_key", None) or "?"
    value = _given(key, argv)
    if value is None:
        value = getattr(cause, "value", None)
    text = _first_line(getattr(cause, "msg", cause))
    if isinstance(cause, (ConfigAttributeError, ConfigKeyError)):
        parent = key.rpartition(".")[0] or "the config"
        return _line(key, value, f"{parent} has no key {key.rpartition('.')[2]!r}")
    m = re.search(r"could not be converted to (\w+)", text)
    if m:
        return _line(key, value, f"must be {_TYPES.get(m.group(1), m.group(1))}")
    return _line(key, value, text)


def _os_error(err: OSError, argv: Sequence[str]) -> str:
    key = "hydra.sweep.dir" if any(a in ("-m", "--multirun") for a in argv) else "hydra.run.dir"
    folder = _given(key, argv) or err.filename
    return _line(key, folder, f"must be a folder that can be written ({err.strerror})")


_INVALID = re.compile(r"^\S+=.* is invalid: ")


def is_bad_input(err: BaseException) -> bool:
    """True for errors that bad input causes; False for bugs, which keep their traceback.

    Composition errors (Hydra, OmegaConf) are bad input; a ValueError only when it has the
    project's ``<key>=<value> is invalid: ...`` form; an OSError only when raised outside the
    task (Hydra creating or writing the output folder), not from inside
    :func:`mbnav.experiment.run`.
    """
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    if isinstance(err, (HydraException, OmegaConfBaseException)):
        return True
    if isinstance(err, ValueError):
        return bool(_INVALID.match(_first_line(err)))
    if isinstance(err, OSError):
        tb, frames = err.__traceback__, []
        while tb is not None:
            frames.append(tb.tb_frame.f_code)
            tb = tb.tb_next
        return not any(c.co_name == "run" and c.co_filename.endswith("mbnav/experiment/trials.py")
                       for c in frames)
    return False


_DELETE = (re.compile(r"^Could not delete from config\. '([^']+)' does not exist"),
           re.compile(r"^Error merging override ~([^\s=]+)"))


_APPEND = re.compile(r"^Could not append to config\. An item is already at '([^']+)'")


def _deletion(err: BaseException) -> str | None:
    """``~key`` that Hydra refused (a key of a schema, or one whose value is null)."""
    text = _first_line(err)
    for pattern in _DELETE:
        m = pattern.match(text)
        if m:
            key = m.group(1)
            return _line(key, "<deleted>", f"must be kept, the run needs it (~{key} deletes "
                         f"it; set a value instead, e.g. {key}=null where null is allowed)")
    return None


def one_line(err: BaseException, argv: Sequence[str] = ()) -> str:
    """A one-line description of ``err`` naming key, value and what is allowed."""
    if isinstance(err, MissingConfigException):
        return _missing_config(err)
    deleted = _deletion(err)
    if deleted is not None:
        return deleted
    m = _APPEND.match(_first_line(err))
    if m:
        key = m.group(1)
        value = _given(key, argv)
        return _line(key, value, f"must be set without '+', as {key}={value} ({key} is "
                     "already in the config; +key=value adds a new key)")
    cause = err.__cause__
    if isinstance(cause, (ValidationError, ConfigAttributeError, ConfigKeyError)):
        return _omegaconf(cause, argv)
    if isinstance(err, (ValidationError, ConfigAttributeError, ConfigKeyError)):
        return _omegaconf(err, argv)
    if isinstance(err, OSError) and not isinstance(err, MissingConfigException):
        return _os_error(err, argv)
    if isinstance(cause, ValueError):
        return _first_line(cause)
    return _first_line(err)
