"""Scanning steering (Baddeley et al. 2012; Ardin et al. 2016): sample headings, turn to the best.

Every ``every`` control periods (k = 0, every, 2·every, ...) the robot renders the camera at its
position with headings θ + δ_i, i = 1 … n, δ_i evenly spaced in [−arc/2, +arc/2] (δ = 0 when
n = 1), without moving, and scores each middle field's novelty d_i. It then turns toward the most
familiar headings, δ* = mean{δ_i : d_i = min d} (ties are common for an MBON, whose novelty is 0
over a whole arc of familiar headings; their centre is taken), at the constant rate that reaches
it by the next scan:

    ω_k = δ* / (every · control_dt)      for the ``every`` periods after a scan

A scan costs n extra renders (n/every per period), reported as ``extra_renders``.

>>> Scan(every=5, arc_deg=60.0, samples=3).offsets_deg().tolist()
[-30.0, 0.0, 30.0]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mbnav.config import check_int, check_real


@dataclass(frozen=True)
class Scan:
    """Scanning policy: ``every`` periods between scans, ``arc_deg`` wide, ``samples`` headings."""

    every: int = 5
    arc_deg: float = 60.0
    samples: int = 7

    def __post_init__(self):
        check_int("every", self.every, 1)
        check_real("arc_deg", self.arc_deg, 0.0, 180.0)
        check_int("samples", self.samples, 1)

    def offsets_deg(self) -> np.ndarray:
        """The n heading offsets (degrees), evenly spaced over the arc."""
        if self.samples == 1:
            return np.zeros(1)
        return np.linspace(-self.arc_deg / 2, self.arc_deg / 2, self.samples)

    def best_offset(self, sim, model, vision) -> float:
        """δ* (radians): the mean of the sampled offsets whose middle field is least novel."""
        x, y, th = sim.pose()
        offs = np.radians(self.offsets_deg())
        views = np.stack([vision.fields(sim.render_at(x, y, th + o))["middle"] for o in offs])
        d = model.novelty(views)
        d = d.detach().cpu().numpy() if hasattr(d, "detach") else np.asarray(d)
        return float(offs[d == d.min()].mean())

    def omega(self, delta: float, control_dt: float) -> float:
        """The turn rate that reaches ``delta`` (rad) by the next scan."""
        return delta / (self.every * control_dt)
