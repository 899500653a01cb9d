"""Opponent MBONs (Le Möel & Wystrach 2020): an attractive and a repulsive memory.

In training the attractive MBON learns the middle fields at the snapshot poses (facing along the
route) and the repulsive MBON the middle fields rendered turned ±``turn_deg`` from the heading
(a learning-walk-like sweep). A query's novelty is their opponent difference, a signed number:

    d_att = Σ_j w^A_j·y_j,   d_rep = Σ_j w^R_j·y_j          (both in [0, Σ_j y_j])
    d(y)  = d_att − d_rep

and the lateral steering ω = α (d_R − d_L)/(|d_L| + |d_R|) (:func:`mbnav.nav.steering.steer`)
follows the difference of the two memories: a side looking like the route is attractive, a side
looking like a turned-away view repulsive.

Example:
    >>> import torch
    >>> o = OpponentMBON(4)
    >>> o.learn(torch.tensor([[True, True, False, False]]),
    ...         torch.tensor([[False, False, True, True]]))
    >>> o.novelty(torch.tensor([[True, True, False, False], [False, False, True, True]])).tolist()
    [-2.0, 2.0]
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from mbnav import theory
from mbnav.config import fence
from mbnav.models._validate import as_codes
from mbnav.models.mbon import MBON


class OpponentMBON(nn.Module):
    """``attractive`` and ``repulsive`` :class:`MBON` s; memory 2·N_KC bits at η = 1."""

    def __init__(self, n_kc: int, learning_rate: float = 1.0, turn_deg: float = 45.0,
                 repulsive_learning_rate: float | None = None):
        super().__init__()
        self.turn_deg = fence("readout.turn_deg", turn_deg, "turn_deg")
        rep = learning_rate if repulsive_learning_rate is None else repulsive_learning_rate
        self.attractive = MBON(n_kc, learning_rate)
        self.repulsive = MBON(n_kc, fence("readout.repulsive_learning_rate", rep,
                                          "repulsive_learning_rate"))
        self.n_kc, self.learning_rate = self.attractive.n_kc, self.attractive.learning_rate
        self.inputs = (("middle", 0.0), ("middle", self.turn_deg), ("middle", -self.turn_deg))

    @property
    def n_learned(self) -> int:
        """Views learned by the attractive MBON."""
        return self.attractive.n_learned

    def reset(self) -> None:
        self.attractive.reset()
        self.repulsive.reset()

    def learn(self, codes, *turned) -> None:
        """Attractive learns ``codes`` (B, N_KC); repulsive learns every array in ``turned``."""
        self.attractive.learn(codes)
        for t in turned:
            self.repulsive.learn(t)

    def novelty(self, codes) -> torch.Tensor:
        """d = d_att − d_rep: (B,) float32 (0-d for a 1-D code); d_rep = Σ_j y_j if the
        repulsive MBON learned nothing."""
        arr, was_1d = as_codes(codes, self.n_kc, binary=True)
        if self.repulsive.n_learned:
            d_rep = self.repulsive.novelty(arr)
        else:
            d_rep = torch.from_numpy(arr.sum(axis=1, dtype=np.int64)).to(torch.float32)
        d = self.attractive.novelty(arr) - d_rep
        return d[0] if was_1d else d

    def memories(self) -> list[MBON]:
        """The MBONs whose zero novelty means "familiar" (the attractive one)."""
        return [self.attractive]

    def check_encoder(self, encoder) -> None:
        """Both MBONs read the encoder's binary codes (the Readout protocol)."""
        self.attractive.check_encoder(encoder)

    def entropy_bound_bits(self, encoder) -> float:
        k = encoder.kappa
        return (theory.mbon_entropy_bits(self.n_kc, k, self.n_learned, self.learning_rate)
                + theory.mbon_entropy_bits(self.n_kc, k, self.repulsive.n_learned,
                                           self.repulsive.learning_rate))

    def size_bits(self) -> int:
        return self.attractive.size_bits() + self.repulsive.size_bits()

    def extra_repr(self) -> str:
        return f"n_kc={self.n_kc}, learning_rate={self.learning_rate}, turn_deg={self.turn_deg}"
