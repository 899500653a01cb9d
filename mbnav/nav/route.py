"""Training routes: a start pose and manual (v, ω, duration) commands.

Units: v in m/s, ω in rad/s (counter-clockwise positive), durations in s. The paper quotes
v_train = 0.5 and v_test = 0.2 in units of 2π·0.0613 ≈ 0.385 m/s (one wheel turn per second); taken
literally its 25 snapshots every 0.5 s would cover only ~2.3 m, too short for its ≥3 m route. So the
routes here keep the paper's timing (25 snapshots, t = 0, 0.5, ..., 12.0 s) and pick v_train so the
route has the paper's geometry; the test speed keeps the paper's ratio v_test / v_train = 0.4.

``ROUTES["paper"]``: the paper's living-room -> bedroom route ((−0.20, 1.00) -> (−3.07, −0.72)
in the paper): start (−0.20, 0.90) heading west, 1.75 m west along y = 0.90 past the kitchen
counter, then one gentle 90° left turn of radius 0.90 m that begins 0.13 m before the bedroom wall,
passes the doorway (y in [0.45, 1.45]) and ends heading south at (−2.85, 0.00), then 1.60 m south to
the end (−2.85, −1.60). Length 4.76 m, v_train = 0.397 m/s (ω = 0.44 rad/s in the turn, 12.6° of
turn between snapshots), 12.0 s, 25 views. Start and end are 3.56 m apart and the bedroom wall rules
out the straight line. A blind robot (ω = 0) drives straight west into the wardrobe and stays
2.4-2.5 m from the end, outside the 2 m success radius.

Why this shape (measured with noisy perfect-memory trials; docs/history/controls.md): with a
tight turn (radius 0.55-0.65 m) that starts inside the doorway, the lateralised steering lags in
the turn and cuts the corner into the door jamb, and perfect memory succeeds in only ~45% of
noisy trials; the gentle turn that starts before the door gives ~100%.

``ROUTES["living"]``: a second route in the living room (start (−1.10, 0.30) heading south, 1.2 m
south, 90° left turn of radius 0.5 m, 1.2 m east), used as the "memory of a different route"
control.

``ROUTES["dining_sofa"]``: the default second route of the fitness check (``mbnav.fitness``):
start (0.60, 0.95) heading west between the dining chairs and the kitchen gap, 0.90 m west, a 90°
left turn of radius 0.90 m (the paper route's), 1.55 m south past the floor lamp to (−1.20, −1.50),
just north of the sofa. 3.86 m, 9.7 s, 20 views. Start and end are 3.04 m apart; a blind robot
drives west through the bedroom doorway to the wardrobe and stops 3.0-3.1 m from the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mbnav.nav.geometry import integrate


@dataclass(frozen=True)
class Route:
    name: str
    start: tuple[float, float, float]
    commands: list[tuple[float, float, float]] = field(default_factory=list)

    def __post_init__(self):
        if len(self.start) != 3:
            raise ValueError(f"start={self.start} is invalid: must be (x, y, theta)")
        if not self.commands:
            raise ValueError(f"commands={self.commands} is invalid: must hold >= 1 "
                             "(v, omega, duration)")
        for c in self.commands:
            if len(c) != 3 or not c[2] > 0:
                raise ValueError(f"command={c} is invalid: must be (v, omega, duration > 0)")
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
            raise ValueError(f"v={v} is invalid: must be > 0")
        k = v / self.speed()
        return Route(self.name, self.start, [(c[0] * k, c[1] * k, c[2] / k) for c in self.commands])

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
        return {"name": self.name, "start": list(self.start),
                "commands": [list(c) for c in self.commands]}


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


_PAPER_LEGS = [("straight", 1.75), ("turn", 90, 0.90), ("straight", 1.60)]
_PAPER_LENGTH = 1.75 + 1.60 + (math.pi / 2) * 0.90
V_TRAIN = _PAPER_LENGTH / 12.0  # 0.397 m/s: 12.0 s of driving, 25 snapshots every 0.5 s
V_TEST = 0.4 * V_TRAIN

ROUTES: dict[str, Route] = {
    "paper": from_legs("paper", (-0.20, 0.90, math.pi), _PAPER_LEGS, V_TRAIN),
    "living": from_legs("living", (-1.10, 0.30, -math.pi / 2),
                        [("straight", 1.20), ("turn", 90, 0.50), ("straight", 1.20)], V_TRAIN),
    "dining_sofa": from_legs("dining_sofa", (0.60, 0.95, math.pi),
                             [("straight", 0.90), ("turn", 90, 0.90), ("straight", 1.55)],
                             V_TRAIN),
}


def get_route(name: str) -> Route:
    if name not in ROUTES:
        raise ValueError(f"route={name!r} is invalid: must be one of {sorted(ROUTES)}")
    return ROUTES[name]
