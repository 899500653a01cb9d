"""The two interfaces a mushroom body is built from: :class:`Encoder` and :class:`Readout`.

``MushroomBody(encoder, readout)`` takes any pair of objects with these members; it never asks
which class they are. A new readout (or encoder) plugs in by implementing the members below,
in its own module, without editing ``MushroomBody``. Both protocols are
``typing.runtime_checkable``: ``isinstance(x, Readout)`` checks that the members exist (not their
signatures), and :func:`check_encoder` / :func:`check_readout` name the first one missing.

Encoder (PN → KC), e.g. ``FlyHash``, ``LSH``, ``PerfectMemory``:

* ``n_pn``, ``n_out``: input and code widths; ``binary``: True for bool codes (hashes), False for
  real codes (pixels); ``kappa``: the fraction of active KCs of a binary code (None otherwise);
* ``encoder(x)``: codes (B, n_out), bool or float32, of views x (B, n_pn) or (n_pn,);
* ``weight_bits()``: bits of W as the paper counts them (Table 1).

Readout (codes → novelty), e.g. ``StoredMemory``, ``MBON``:

* ``learn(codes)``, ``novelty(codes)`` → (B,) float32 (lower = more familiar; before anything
  is learned it raises through :func:`require_learned`), ``reset()``, ``n_learned``;
* ``size_bits()``: bits of memory it holds now;
* ``check_encoder(encoder)``: raise ValueError (naming the key, e.g. ``readout.n_kc``) unless it
  can read that encoder's codes (an MBON needs binary codes of width ``n_kc``);
* ``entropy_bound_bits(encoder)``: the Shannon bound of its memory for that encoder's codes
  (i.i.d. Bernoulli(κ) bits: n_items·N_KC·H(κ) for stored hashes).

One optional Readout member: ``inputs``, the view sets it learns from, as a tuple of
``(field, heading offset in degrees)`` with field ``left``, ``middle`` or ``right``; training
(:func:`mbnav.nav.training.teach`) then calls ``learn(codes_1, codes_2, ...)``, one code set per
entry (e.g. ``BilateralMBON``: left and right fields; ``OpponentMBON``: the middle fields and
those turned ±δ). Without it a readout learns the middle fields, ``learn(codes)``.
:func:`readout_inputs` reads and checks it.

Example: a readout that remembers only the mean code (one of many possible MBON variants)::

    >>> import torch
    >>> from mbnav.models import MushroomBody, PerfectMemory
    >>> class MeanCode:
    ...     def __init__(self): self.reset()
    ...     def reset(self): self.sum, self.n_learned = 0.0, 0
    ...     def learn(self, codes):
    ...         self.sum = self.sum + codes.sum(0)
    ...         self.n_learned += len(codes)
    ...     def novelty(self, codes):
    ...         require_learned(self.n_learned)
    ...         return (codes - self.sum / self.n_learned).norm(dim=-1)
    ...     def size_bits(self): return 0 if self.n_learned == 0 else 32 * len(self.sum)
    ...     def check_encoder(self, encoder): pass
    ...     def entropy_bound_bits(self, encoder): return float(self.size_bits())
    >>> isinstance(MeanCode(), Readout)
    True
    >>> mb = MushroomBody(PerfectMemory(4), MeanCode())
    >>> mb.learn(torch.tensor([[0.0, 0, 0, 0], [2, 2, 2, 2]]))
    >>> mb.novelty(torch.tensor([[1.0, 1, 1, 1]])).tolist()
    [0.0]

Classes of one's own in a run (``python -m mbnav.run encoder._target_=mymodel.Name``; see
docs/own_model.md): :func:`locate` imports the class, :func:`target_schema` gives the config
keys it takes (its constructor's arguments), and :func:`check_built` checks what it built
against the protocol, all with the project's one-line errors naming ``<group>._target_``.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import numbers
from collections.abc import Collection, Iterable
from typing import Any, Protocol, runtime_checkable

import numpy as np
import torch

from mbnav.config import fail, invalid


@runtime_checkable
class Encoder(Protocol):
    """PN → KC encoder: see the module docstring."""

    n_pn: int
    n_out: int
    binary: bool
    kappa: float | None

    def __call__(self, x: Any) -> torch.Tensor: ...

    def weight_bits(self) -> int: ...


@runtime_checkable
class Readout(Protocol):
    """Codes → novelty readout: see the module docstring."""

    n_learned: int

    def learn(self, codes: Any) -> None: ...

    def novelty(self, codes: Any) -> torch.Tensor: ...

    def reset(self) -> None: ...

    def size_bits(self) -> int: ...

    def check_encoder(self, encoder: Encoder) -> None: ...

    def entropy_bound_bits(self, encoder: Encoder) -> float: ...


def _members(proto: type) -> list[str]:
    names = [*getattr(proto, "__annotations__", {})]
    return names + [n for n in vars(proto) if not n.startswith("_") and n not in names]


def _check(obj: object, proto: type, name: str, extra: tuple[str, ...] = ()) -> None:
    if isinstance(obj, proto):
        return
    missing = next(m for m in [*_members(proto), *extra] if not hasattr(obj, m))
    raise fail(name, type(obj).__name__, f"{'an' if name == 'encoder' else 'a'} {name} with "
               f".{missing} (the {proto.__name__} protocol, mbnav.models.protocols)")


def check_encoder(encoder: object) -> None:
    """Raise ValueError naming the first member of :class:`Encoder` that ``encoder`` lacks."""
    _check(encoder, Encoder, "encoder", ("__call__",))


def check_readout(readout: object) -> None:
    """Raise ValueError naming the first member of :class:`Readout` that ``readout`` lacks."""
    _check(readout, Readout, "readout")


FIELDS = ("left", "middle", "right")


def readout_inputs(readout: object) -> tuple[tuple[str, float], ...] | None:
    """A readout's optional ``inputs`` (see the module docstring), checked: None when it has
    none (it learns the middle fields); ValueError ``readout.inputs=...`` unless it is a
    non-empty sequence of (field in left/middle/right, finite offset in degrees)."""
    inputs = getattr(readout, "inputs", None)
    if inputs is None:
        return None
    allowed = ("a non-empty tuple of (field, offset_deg): field one of left, middle, right, "
               "offset_deg a finite number of degrees")
    if isinstance(inputs, (str, bytes)) or not isinstance(inputs, Iterable):
        raise fail("readout.inputs", inputs, allowed)
    out = []
    for item in inputs:
        if isinstance(item, (str, bytes)) or not isinstance(item, Iterable) or len(item) != 2:
            raise fail("readout.inputs", inputs, allowed)
        name, offset = item
        if name not in FIELDS or isinstance(offset, bool) or not isinstance(offset, numbers.Real) \
                or not np.isfinite(offset):
            raise fail("readout.inputs", inputs, allowed)
        out.append((str(name), float(offset)))
    if not out:
        raise fail("readout.inputs", inputs, allowed)
    return tuple(out)


def require_learned(n_learned: int) -> None:
    """The readouts' guard: novelty is undefined before the first ``learn``."""
    if n_learned == 0:
        raise fail("n_learned", 0, ">= 1: learn something before asking for novelty")


#: Each member as the one-line error of :func:`check_built` describes it.
DESCRIPTIONS = {
    "n_pn": "n_pn (int: pixels a view)", "n_out": "n_out (int: code width)",
    "binary": "binary (bool)", "kappa": "kappa (float or None)",
    "__call__": "forward(x) -> codes (B, n_out)", "weight_bits": "weight_bits() -> int",
    "n_learned": "n_learned (int)", "learn": "learn(codes)",
    "novelty": "novelty(codes) -> (B,) float32", "reset": "reset()",
    "size_bits": "size_bits() -> int", "check_encoder": "check_encoder(encoder)",
    "entropy_bound_bits": "entropy_bound_bits(encoder) -> float",
}


def missing_members(obj: object, proto: type) -> list[str]:
    """The members of ``proto`` (:class:`Encoder` or :class:`Readout`) that ``obj`` lacks, in
    the protocol's order; an ``nn.Module`` without its own ``forward`` lacks ``__call__``."""
    names = [*_members(proto), *(("__call__",) if proto is Encoder else ())]
    gone = [m for m in dict.fromkeys(names) if not hasattr(obj, m)]
    if proto is Encoder and isinstance(obj, torch.nn.Module) \
            and type(obj).forward is torch.nn.Module.forward:
        gone.append("__call__")
    return gone


def locate(target: object, key: str) -> Any:
    """The object a dotted path ``module.Name`` (or ``module.Class.attr``) names, imported like
    ``hydra.utils.instantiate`` imports a ``_target_``; ValueError naming ``key`` otherwise."""
    parts = str(target).split(".")
    if len(parts) < 2 or not all(p.isidentifier() for p in parts):
        raise fail(key, target, "a dotted path module.Name to a class", as_typed=True)
    err: ImportError | None = None
    for cut in range(len(parts) - 1, 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError as e:
            if not ".".join(parts[:cut]).startswith(str(e.name)):
                raise fail(key, target, f"importable: importing {'.'.join(parts[:cut])} failed "
                           f"({e})", as_typed=True) from None
            err = err or e
            continue
        except ImportError as e:
            raise fail(key, target, f"importable ({e})", as_typed=True) from None
        try:
            for name in parts[cut:]:
                obj = getattr(obj, name)
        except AttributeError:
            raise fail(key, target, f"importable: module {'.'.join(parts[:cut])} has no "
                       f"{'.'.join(parts[cut:])}", as_typed=True) from None
        return obj
    raise fail(key, target, f"importable ({err}: put the folder that holds the module on "
               "PYTHONPATH, or start python -m mbnav.run in it)", as_typed=True)


def constructor_arguments(obj: Any) -> tuple[list[str], list[str]] | None:
    """``(arguments, required)`` that a class's constructor (or a function) takes by keyword;
    None when it takes ``**kwargs`` or has no signature (any key may then be right)."""
    try:
        params = inspect.signature(obj).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    named = [p for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    return [p.name for p in named], [p.name for p in named if p.default is p.empty]


def target_schema(group: str, keys: Iterable[str], target: object,
                  filled: Collection[str] = ()) -> type | None:
    """A schema for a ``<group>`` option whose ``_target_`` has none in :mod:`mbnav.config` (a
    class of one's own, or a shipped readout without a dataclass): its fields are ``_target_``
    and the constructor's arguments, so that :func:`mbnav.config.validation.check_known_keys`
    names an unknown key and the keys there are. ``filled`` are the run-time sizes
    :func:`mbnav.experiment.build_model` passes when the constructor takes them. ValueError if the
    target does not import or a required argument is neither a key nor filled; None when the
    constructor takes ``**kwargs``."""
    key = f"{group}._target_"
    args = constructor_arguments(locate(target, key))
    if args is None:
        return None
    names, required = args
    keys = set(keys)
    for name in required:
        if name not in keys and name not in filled:
            raise invalid(f"{group}.{name}", "<unset>", f"must be set: {target}() takes {name} "
                          f"without a default (add +{group}.{name}=...)", as_typed=True)
    fields = [("_target_", str), *((n, Any) for n in names if n != "_target_")]
    return dataclasses.make_dataclass(f"{str(target).rsplit('.', 1)[-1]}Arguments", fields)


def _bad_value(obj: Any, n_pn: int | None) -> str | None:
    """What is wrong with a built encoder's sizes, flags and codes (None: nothing)."""
    def integer(v):
        return isinstance(v, numbers.Integral) and not isinstance(v, bool)

    if not integer(obj.n_out) or obj.n_out < 1:
        return f"n_out an int >= 1 (it is {obj.n_out!r})"
    if n_pn is not None and obj.n_pn != n_pn:
        return f"n_pn = {n_pn}, the pixels of a view (it is {obj.n_pn!r})"
    if not isinstance(obj.binary, bool):
        return f"binary a bool (it is {obj.binary!r})"
    if obj.kappa is not None and not (isinstance(obj.kappa, numbers.Real)
                                      and 0 <= obj.kappa <= 1):
        return f"kappa None or a fraction in [0, 1] (it is {obj.kappa!r})"
    if type(obj).__module__.split(".")[0] == "mbnav":
        return None                 # the shipped encoders: tested, not probed at every build
    with torch.no_grad():
        codes = obj(np.zeros((2, obj.n_pn), np.uint8))
    dtype = "torch.bool" if obj.binary else "a float dtype"
    if not isinstance(codes, torch.Tensor) or tuple(codes.shape) != (2, obj.n_out) or \
            (codes.dtype != torch.bool if obj.binary else not codes.dtype.is_floating_point):
        got = (f"{tuple(codes.shape)} {codes.dtype}" if isinstance(codes, torch.Tensor)
               else type(codes).__name__)
        return (f"forward(x) -> a torch tensor (B, n_out) of {dtype}: for x = 2 uint8 views "
                f"(2, {obj.n_pn}) it gave {got}, not (2, {obj.n_out})")
    return None


def check_built(obj: object, proto: type, key: str, target: object,
                n_pn: int | None = None) -> None:
    """Raise one ValueError line ``<key>=<target> is invalid: must provide ...`` naming every
    member of ``proto`` that ``obj`` lacks; for an :class:`Encoder` also its sizes and flags
    (``n_pn`` equal to ``n_pn`` if given) and, for a class outside mbnav, the shape and dtype of
    its codes for two blank views."""
    gone = missing_members(obj, proto)
    where = f"the {proto.__name__} protocol: mbnav.models.protocols, docs/own_model.md"
    if gone:
        raise invalid(key, target, f"must provide {', '.join(DESCRIPTIONS[m] for m in gone)} "
                      f"({type(obj).__name__} has not; {where})", as_typed=True)
    if proto is Encoder:
        bad = _bad_value(obj, n_pn)
        if bad is not None:
            raise invalid(key, target, f"must have {bad} ({where})", as_typed=True)
    elif not isinstance(obj.n_learned, numbers.Integral):
        raise invalid(key, target, f"must have n_learned an int (it is {obj.n_learned!r}; "
                      f"{where})", as_typed=True)
