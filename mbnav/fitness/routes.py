"""Routes of the fitness check: resolve a route spec (scripted name, planned name, waypoints) on a
world, name it for tables and files, and check every spec on every world seed before any run."""

from __future__ import annotations


def resolve_route(spec, world, speed: float | None = None):
    """A Route from a name in ``mbnav.nav.ROUTES``, a Route object, or waypoints planned on
    ``world`` by ``plan_route`` at ``speed`` (default the paper's v_train): a name in
    ``mbnav.nav.planner.WAYPOINT_ROUTES``, ``"x,y;x,y;..."`` or a list of (x, y)."""
    from mbnav.nav.planner import WAYPOINT_ROUTES, plan_route
    from mbnav.nav.route import ROUTES, V_TRAIN, Route, get_route

    v = V_TRAIN if speed is None else speed
    if isinstance(spec, Route):
        return spec
    if isinstance(spec, str) and spec in WAYPOINT_ROUTES and spec not in ROUTES:
        return plan_route(world, WAYPOINT_ROUTES[spec], speed=v, name=spec)
    if isinstance(spec, str) and ";" not in spec:
        if spec not in ROUTES:
            raise ValueError(f"route={spec!r} is invalid: must be one of {sorted(ROUTES)} "
                             f"(scripted), {sorted(WAYPOINT_ROUTES)} (planned) or 'x,y;x,y;...'")
        return get_route(spec)
    pts = spec
    if isinstance(spec, str):
        try:
            pts = [tuple(float(c) for c in p.split(",")) for p in spec.split(";") if p.strip()]
        except ValueError:
            raise ValueError(f"route={spec!r} is invalid: must be a route name or "
                             "'x,y;x,y;...' waypoints") from None
    return plan_route(world, pts, speed=v, name=route_label(spec))


def route_label(spec) -> str:
    """Short name of a route spec for tables and file names."""
    if hasattr(spec, "name"):
        return str(spec.name)
    if isinstance(spec, str) and ";" not in spec:
        return spec
    pts = spec if not isinstance(spec, str) else spec.split(";")
    return f"planned{len(pts)}"


def check_routes(routes, world: str, world_seeds, v_train: float | None = None) -> None:
    """Resolve every route on every world seed's geometry (no PyBullet) so that a bad name or
    waypoint fails at once with its ValueError, before any worker starts."""
    from mbnav.sim import make_world

    for ws in world_seeds:
        w = make_world(world, int(ws))
        for r in routes:
            resolve_route(r, w, v_train)
