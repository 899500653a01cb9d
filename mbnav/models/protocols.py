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
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import torch

from mbnav.checks import fail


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


def require_learned(n_learned: int) -> None:
    """The readouts' guard: novelty is undefined before the first ``learn``."""
    if n_learned == 0:
        raise fail("n_learned", 0, ">= 1: learn something before asking for novelty")
