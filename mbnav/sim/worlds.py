"""The world registry: every world's name, builder and knobs, and :func:`make_world`.

Each world module registers its builders here when it is imported (``register_world`` at the
bottom of :mod:`mbnav.sim.apartment` and :mod:`mbnav.sim.tussocks`); importing :mod:`mbnav.sim`
imports them all, so :data:`WORLDS` and :data:`WORLD_OPTIONS` are complete whenever this module
is reached through the package. A builder takes the world seed as its first argument and the
world's options (the ``world.*`` config keys other than ``name`` and ``seed``) as keywords, and
returns a :class:`mbnav.sim.world.World`.
"""

from __future__ import annotations

from collections.abc import Callable

from mbnav.config import fail, invalid
from mbnav.sim.world import World

#: Builder of each world by name: ``WORLDS[name](seed, **options) -> World``.
WORLDS: dict[str, Callable[..., World]] = {}
#: Options each world takes beyond its seed (the world.* config keys); a world without
#: options has no entry.
WORLD_OPTIONS: dict[str, tuple[str, ...]] = {}


def register_world(name: str, builder: Callable[..., World], options: tuple[str, ...] = ()) -> None:
    """Register ``builder`` as the world ``name`` taking the keyword ``options``."""
    if name in WORLDS and WORLDS[name] is not builder:
        raise fail("world", name, "a name not yet registered (taken by "
                   f"{WORLDS[name].__module__}.{WORLDS[name].__qualname__})")
    WORLDS[name] = builder
    if options:
        WORLD_OPTIONS[name] = tuple(options)


def make_world(name: str, seed: int = 0, **options) -> World:
    """The world ``name`` for ``seed``; ``options``: that world's knobs (:data:`WORLD_OPTIONS`)."""
    if name not in WORLDS:
        raise fail("world", name, f"one of {sorted(WORLDS)}")
    allowed = WORLD_OPTIONS.get(name, ())
    extra = sorted(set(options) - set(allowed))
    if extra:
        raise invalid(f"world.{extra[0]}", options[extra[0]], f"world={name!r} takes "
                      f"{', '.join(allowed) if allowed else 'no options'}", as_typed=True)
    return WORLDS[name](seed, **options)
