"""Training routes: a start pose and manual (v, ω, duration) commands.

Units: v in m/s, ω in rad/s (counter-clockwise positive), durations in s.

``ROUTES["paper"]``: the authors' fixed Rs_int route, driven as they drove it. Their robot starts at
world (−1.0, −0.2) in the living room heading +x and runs 125 control periods of 0.1 s at a linear
command of 0.5, with angular commands −0.05 for 15 periods, then +0.1 for 60, −0.1 for 25 and
+0.05 for 25 (a positive command turns clockwise). It takes 25 views, one every 0.5 s
(t = 0, 0.5, …, 12.0 s). The commands are in the robot's action units; a unicycle fit of the
commands to the route's end in the paper's figures, world (0.72, −3.07), gives

    v = 0.696 m/s per linear unit   (v_train = 0.348 m/s, v_test = 0.2 units = 0.139 m/s)
    ω = 3.97 rad/s per angular unit (clockwise; so the paper's steering gain α = 1 is 3.97 rad/s)

(:data:`PAPER_V_UNIT`, :data:`PAPER_W_UNIT`). A differential drive's limit 2·v_max/axle gives
3.75 rad/s, so the two scales agree. The path is 4.35 m long: east, a slight left, a long right
curve past the east end of the sofa, and south to (0.72, −3.06), heading south (−91°). Start and
end are 3.33 m apart, and the sofa blocks the straight line. The paper's figures plot (y, −x) of
this frame (``frame="paper"`` in :mod:`mbnav.analysis`). A blind robot (ω = 0) drives east into
the dining table and stops 2.9 m from the end, outside the 2 m success radius.

``ROUTES["kitchen_bedroom"]``: the package's earlier stand-in for the paper's route, placed from the
paper's figure coordinates read as world coordinates: start (−0.20, 0.90) heading west, 1.75 m
west past the kitchen counter, a 90° left turn of radius 0.90 m through the bedroom doorway
(y in [0.45, 1.45]) and 1.60 m south to (−2.85, −1.60). 4.76 m at 0.397 m/s, 12.0 s, 25 views.
The turn starts before the door because, with a tight turn (radius 0.55-0.65 m) that starts
inside the doorway, the lateralised steering lagged and cut the corner into the door jamb
(docs/history/controls.md).

``ROUTES["living"]``: a second route in the living room (start (−1.10, 0.30) heading south, 1.2 m
south, 90° left turn of radius 0.5 m, 1.2 m east), used as the "memory of a different route"
control.

``ROUTES["dining_sofa"]``: the default second route of the fitness check (``mbnav.fitness``):
start (0.60, 0.95) heading west between the dining chairs and the kitchen gap, 0.90 m west, a 90°
left turn of radius 0.90 m, 1.55 m south past the floor lamp to (−1.20, −1.50), just north of the
sofa. 3.86 m, 9.7 s, 20 views. Start and end are 3.04 m apart; a blind robot drives west through
the bedroom doorway to the wardrobe and stops 3.0-3.1 m from the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mbnav.config import fail, invalid
from mbnav.nav.geometry import integrate


@dataclass(frozen=True)
class Route:
    name: str
    start: tuple[float, float, float]
    commands: list[tuple[float, float, float]] = field(default_factory=list)
    last_view: float | None = None  # s: the last snapshot time; None: up to and incl. the end

    def __post_init__(self):
        if len(self.start) != 3:
            raise fail("start", self.start, "(x, y, theta)", as_typed=True)
        if not self.commands:
            raise invalid("commands", self.commands, "must hold >= 1 (v, omega, duration)",
                          as_typed=True)
        for c in self.commands:
            if len(c) != 3 or not c[2] > 0:
                raise fail("command", c, "(v, omega, duration > 0)", as_typed=True)
        if self.last_view is not None and not 0 <= self.last_view <= self.duration():
            raise fail("last_view", self.last_view, f"in [0, {self.duration():g}] (s), or None "
                       "for the route's end", as_typed=True)
        object.__setattr__(self, "start", tuple(float(s) for s in self.start))
        object.__setattr__(self, "commands", [tuple(float(x) for x in c) for c in self.commands])

    def duration(self) -> float:
        return sum(c[2] for c in self.commands)

    def length(self) -> float:
        """Commanded path length Σ |v|·duration (m)."""
        return sum(abs(c[0]) * c[2] for c in self.commands)

    def speed(self) -> float:
        """The largest commanded |v| (m/s)."""
        return max(abs(c[0]) for c in self.commands)

    def scaled(self, v: float) -> Route:
        """The same geometry at top linear speed ``v``: v, ω × k, durations ÷ k, k = v/speed."""
        if not v > 0:
            raise fail("v", v, "> 0", as_typed=True)
        k = v / self.speed()
        return Route(self.name, self.start, [(c[0] * k, c[1] * k, c[2] / k) for c in self.commands],
                     None if self.last_view is None else self.last_view / k)

    def command_at(self, t: float) -> tuple[float, float]:
        """(v, ω) active at time t (the last command after the end)."""
        acc = 0.0
        for v, w, d in self.commands:
            acc += d
            if t < acc:
                return v, w
        return self.commands[-1][:2]

    def end_pose(self) -> tuple[float, float, float]:
        """Pose after integrating the commands exactly (unicycle kinematics, no physics)."""
        x, y, th = self.start
        for v, w, d in self.commands:
            x, y, th = integrate(x, y, th, v, w, d)
        return x, y, th

    def to_dict(self) -> dict:
        d = {"name": self.name, "start": list(self.start),
             "commands": [list(c) for c in self.commands]}
        if self.last_view is not None:
            d["last_view"] = float(self.last_view)
        return d


def from_legs(name: str, start, legs, v: float) -> Route:
    """Route from legs ``("straight", m)`` or ``("turn", degrees CCW, radius m)`` at speed v."""
    cmds = []
    for leg in legs:
        if leg[0] == "straight":
            cmds.append((v, 0.0, leg[1] / v))
        else:
            ang, r = math.radians(leg[1]), leg[2]
            w = math.copysign(v / r, ang)
            cmds.append((v, w, abs(ang) / abs(w)))
    return Route(name, start, cmds)


PAPER_V_UNIT = 0.696  # m/s per linear action unit (the unicycle fit in the module docstring)
PAPER_W_UNIT = 3.97   # rad/s per angular action unit, clockwise positive
PAPER_PERIOD = 0.1    # s per action
PAPER_ALPHA = PAPER_W_UNIT  # the paper's steering gain α = 1, in rad/s


def from_actions(name: str, start, linear: float, angular: list[tuple[float, int]],
                 last_view: float | None = None, period: float = PAPER_PERIOD,
                 v_unit: float = PAPER_V_UNIT, w_unit: float = PAPER_W_UNIT) -> Route:
    """Route from the authors' action units: ``linear`` (constant) and ``angular`` as
    (command, periods) pairs, clockwise positive; converted to m/s and CCW rad/s."""
    cmds = [(linear * v_unit, -a * w_unit, n * period) for a, n in angular]
    return Route(name, start, cmds, last_view)


_PAPER_ACTIONS = [(-0.05, 15), (0.1, 60), (-0.1, 25), (0.05, 25)]
V_TRAIN = 0.5 * PAPER_V_UNIT  # 0.348 m/s
V_TEST = 0.2 * PAPER_V_UNIT   # 0.139 m/s = 0.4 · V_TRAIN

_KB_LEGS = [("straight", 1.75), ("turn", 90, 0.90), ("straight", 1.60)]
_KB_SPEED = (1.75 + 1.60 + (math.pi / 2) * 0.90) / 12.0  # 0.397 m/s: 12.0 s, 25 views

ROUTES: dict[str, Route] = {
    "paper": from_actions("paper", (-1.0, -0.2, 0.0), 0.5, _PAPER_ACTIONS, last_view=12.0),
    "kitchen_bedroom": from_legs("kitchen_bedroom", (-0.20, 0.90, math.pi), _KB_LEGS, _KB_SPEED),
    "living": from_legs("living", (-1.10, 0.30, -math.pi / 2),
                        [("straight", 1.20), ("turn", 90, 0.50), ("straight", 1.20)], _KB_SPEED),
    "dining_sofa": from_legs("dining_sofa", (0.60, 0.95, math.pi),
                             [("straight", 0.90), ("turn", 90, 0.90), ("straight", 1.55)],
                             _KB_SPEED),
}


def get_route(name: str) -> Route:
    if name not in ROUTES:
        raise fail("route", name, f"one of {sorted(ROUTES)}")
    return ROUTES[name]
