"""Scanning steering (Baddeley et al. 2012; Ardin et al. 2016): sample headings, turn to the best.

Every ``every`` control periods (k = 0, every, 2·every, ...) the robot renders the camera at its
position with headings θ + δ_i, i = 1 … n, δ_i evenly spaced in [−arc/2, +arc/2] (δ = 0 when
n = 1), without moving, and scores each middle field's novelty d_i. It then turns toward the
most familiar headings, δ* = mean{δ_i : d_i = min d} (ties are common for an MBON, whose novelty
is 0 over a whole arc of familiar headings; their centre is taken), at the constant rate that
reaches it by the next scan:

    ω_k = δ* / (every · control_dt)      for the ``every`` periods after a scan

A scan costs n extra renders (n/every per period), counted in ``extra_renders``. The readout is
any (``steering=scan`` with ``readout=mbon`` is the scanning MBON, spelled ``readout=mbon_scan``);
the lateral novelties d_L, d_R of each period are still scored and recorded, not used.

>>> ScanSteering(every=5, arc_deg=60.0, samples=3).offsets_deg().tolist()
[-30.0, 0.0, 30.0]
"""

from __future__ import annotations

import numpy as np

from mbnav.config import fence


class ScanSteering:
    """The scanning policy (:class:`mbnav.nav.steering.Steering`): ``every`` periods between
    scans, ``arc_deg`` wide, ``samples`` headings a scan; ranges: ``steering.*`` of
    :data:`mbnav.config.FENCE`."""

    def __init__(self, every: int = 5, arc_deg: float = 60.0, samples: int = 7):
        self.every = fence("steering.every", every, "every")
        self.arc_deg = fence("steering.arc_deg", arc_deg, "arc_deg")
        self.samples = fence("steering.samples", samples, "samples")
        self.reset()

    def reset(self) -> None:
        """Before a trial: no scan made yet, no turn under way."""
        self.extra_renders, self._omega = 0, 0.0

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

    def rate(self, delta: float, control_dt: float) -> float:
        """The turn rate that reaches ``delta`` (rad) by the next scan."""
        return delta / (self.every * control_dt)

    def omega(self, k: int, d_left: float, d_right: float, sim, model, vision) -> float:
        """Period ``k``: scan when ``k`` is a multiple of ``every``, else keep the last turn."""
        if k % self.every == 0:
            self._omega = self.rate(self.best_offset(sim, model, vision), sim.control_dt)
            self.extra_renders += self.samples
        return self._omega

    def __repr__(self) -> str:
        return f"ScanSteering(every={self.every}, arc_deg={self.arc_deg}, samples={self.samples})"
