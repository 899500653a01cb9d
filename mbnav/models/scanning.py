"""An MBON whose robot scans (Baddeley et al. 2012; Ardin et al. 2016): same memory, plus a policy.

The memory is a plain :class:`~mbnav.models.mbon.MBON` (w_j ← w_j·(1 − η) for learned KCs,
d(y) = Σ_j w_j·y_j). ``scan`` holds the scanning policy that the trial loop runs
(:mod:`mbnav.nav.scanning`): every ``every`` control periods the robot renders the middle field
at ``samples`` headings θ + δ_i, δ_i evenly spaced in [−arc/2, +arc/2], and turns toward
δ* = argmin_i d(y(θ + δ_i)) over the next ``every`` periods:

    ω = δ* / (every · control_dt)

That costs ``samples`` extra renders per scan, i.e. samples/every per period.

Example:
    >>> s = ScanningMBON(8, every=5, arc_deg=60.0, samples=7)
    >>> s.scan
    (5, 60.0, 7)
"""

from __future__ import annotations

from mbnav.config import check_int, check_real
from mbnav.models.mbon import MBON


class ScanningMBON(MBON):
    """:class:`MBON` plus ``scan = (every, arc_deg, samples)``; memory as the MBON's."""

    def __init__(self, n_kc: int, learning_rate: float = 1.0, every: int = 5,
                 arc_deg: float = 60.0, samples: int = 7):
        super().__init__(n_kc, learning_rate)
        self.scan = (check_int("every", every, 1),
                     check_real("arc_deg", arc_deg, 0.0, 180.0),
                     check_int("samples", samples, 1))

    def extra_repr(self) -> str:
        every, arc, samples = self.scan
        return f"{super().extra_repr()}, every={every}, arc_deg={arc}, samples={samples}"
