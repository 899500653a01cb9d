"""The one config package: the rules of every user-facing setting and the one error helper.

- :mod:`mbnav.config.rules`: :data:`FENCE`, the type and range of every numeric key, the
  checks (``fence``, ``check_int``, ``check_real``, ...) and :func:`invalid` / :func:`fail`,
  the one helper every ``<name>=<value> is invalid: must be <allowed>`` goes through;
- :mod:`mbnav.config.validation`: :func:`validate`, the whole composed config (ranges,
  relations between keys, unknown keys, model sizes);
- :mod:`mbnav.config.schema`: the structured-config dataclasses of ``conf/`` (Hydra's
  ConfigStore) and the resolvers of run-folder names;
- :mod:`mbnav.config.errors`: bad command-line input (Hydra's and OmegaConf's errors) as one line.

Importing ``mbnav.config`` imports no Hydra (the models use its rules); ``validate``,
``Config`` and ``OPTIONS`` load the Hydra parts on first use.
"""

from mbnav.config.rules import (
    CHOICES,
    FENCE,
    SEED_MAX,
    Int,
    NonNeg,
    Pos,
    Rule,
    check_finite,
    check_int,
    check_kappa,
    check_real,
    fail,
    fence,
    invalid,
)

__all__ = ["CHOICES", "FENCE", "SEED_MAX", "Int", "NonNeg", "Pos", "Rule", "check_finite",
           "check_int", "check_kappa", "check_real", "fail", "fence", "invalid", "validate"]

_LAZY = {"validate": "mbnav.config.validation", "Config": "mbnav.config.schema",
         "OPTIONS": "mbnav.config.schema"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'mbnav.config' has no attribute {name!r}")
