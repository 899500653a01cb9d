"""A single mushroom-body output neuron (MBON) with plastic KC→MBON weights (Ardin et al. 2016).

    w_j ← 1                      at reset
    w_j ← w_j·(1 − η)  for every KC j active in a learned view   (anti-Hebbian depression)
    d(y) = Σ_j w_j·y_j           novelty

With ``weight_bits = b`` the depression saturates after L − 1 = 2^b − 1 views, so a weight is one
of L levels and costs b bits (graded depression at a fixed memory):

    w_j = (1 − η)^{min(c_j, L − 1)},   c_j = number of learned views in which KC j was active

With η = 1 a learned KC is silenced for good, and d(y) is the number of active KCs never active in
training. For m independent views with bits ~ Bernoulli(κ), E[d] = N_KC·κ·(1 − κ)^m and
P(d = 0) = (1 − κ(1 − κ)^m)^N_KC (see :mod:`mbnav.theory`).

Example:
    >>> import torch
    >>> mbon = MBON(4)
    >>> mbon.learn(torch.tensor([[True, True, False, False]]))
    >>> mbon.novelty(torch.tensor([[True, False, True, True]])).tolist()
    [2.0]
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from mbnav import theory
from mbnav.config import check_int, fail, fence
from mbnav.models._validate import as_codes
from mbnav.models.protocols import require_learned


class MBON(nn.Module):
    """One output neuron; ``weights`` is a float32 (N_KC,) buffer, ``learned`` (the number of
    learned views) an int64 one, so ``state_dict()`` holds all that was learned.

    ``size_bits()``: at η = 1 each weight is 0 or 1, so N_KC bits; with ``weight_bits = b``,
    b·N_KC bits; else (η < 1) the weights are real, stored as float32: 32·N_KC bits. The count
    does not depend on how many views were learned.
    """

    def __init__(self, n_kc: int, learning_rate: float = 1.0, weight_bits: int | None = None):
        super().__init__()
        self.n_kc = check_int("n_kc", n_kc, 1)
        self.learning_rate = fence("readout.learning_rate", learning_rate, "learning_rate")
        self.weight_bits = fence("readout.weight_bits", weight_bits, "weight_bits")
        self.register_buffer("weights", torch.ones(self.n_kc))
        self.register_buffer("learned", torch.zeros((), dtype=torch.int64))  # saved with weights

    @property
    def n_learned(self) -> int:
        return int(self.learned)

    @n_learned.setter
    def n_learned(self, value: int) -> None:
        self.learned.fill_(int(value))

    def reset(self) -> None:
        """Weights back to 1; nothing learned."""
        self.weights.fill_(1.0)
        self.n_learned = 0

    def learn(self, codes) -> None:
        """Depress the weights of the KCs active in each view of codes (B, N_KC) or (N_KC,), bool.

        Views are applied in turn; since the updates commute this is w ← w·(1 − η)^c with c the
        number of views in which KC j is active.
        """
        arr, _ = as_codes(codes, self.n_kc, binary=True)
        counts = torch.from_numpy(arr.sum(axis=0, dtype=np.int64))  # (N_KC,)
        if self.learning_rate == 1.0:
            self.weights[counts > 0] = 0.0
        elif self.weight_bits is not None:
            step = np.log(1.0 - self.learning_rate)
            old = torch.round(torch.log(self.weights.double()) / step).to(torch.int64)
            level = torch.clamp(old + counts, max=2 ** self.weight_bits - 1)
            self.weights.copy_(torch.exp(level.double() * step).float())
        else:
            factor = torch.pow(torch.tensor(1.0 - self.learning_rate, dtype=torch.float64), counts)
            self.weights.copy_((self.weights.double() * factor).float())
        self.n_learned += arr.shape[0]

    def novelty(self, codes) -> torch.Tensor:
        """d = Σ_j w_j·y_j for each code: (B,) float32 (0-d for a 1-D code)."""
        require_learned(self.n_learned)
        arr, was_1d = as_codes(codes, self.n_kc, binary=True)
        d = torch.from_numpy(arr).to(torch.float32) @ self.weights  # (B,)
        return d[0] if was_1d else d

    def memories(self) -> list[MBON]:
        """The MBONs whose zero novelty means "familiar": this one."""
        return [self]

    def silenced_fraction(self, below: float = 0.5) -> float:
        """Fraction of KC→MBON weights depressed below ``below`` (at η = 1: the weights at 0)."""
        return float((self.weights < below).float().mean())

    def size_bits(self) -> int:
        """N_KC bits at η = 1 (binary weights), b·N_KC with weight_bits = b, else 32·N_KC."""
        if self.learning_rate == 1.0:
            return self.n_kc
        return self.n_kc * (32 if self.weight_bits is None else self.weight_bits)

    def check_encoder(self, encoder) -> None:
        """The MBON reads binary codes of width ``n_kc`` (the Readout protocol)."""
        if not encoder.binary:
            raise fail("encoder", type(encoder).__name__,
                       "a binary encoder (FlyHash or LSH) when readout is an MBON")
        if self.n_kc != encoder.n_out:
            raise fail("readout.n_kc", self.n_kc, f"equal to encoder.n_out={encoder.n_out}")

    def entropy_bound_bits(self, encoder) -> float:
        """The weights' entropy after the views learned (:func:`mbnav.theory.mbon_entropy_bits`)."""
        return theory.mbon_entropy_bits(self.n_kc, encoder.kappa, self.n_learned,
                                        self.learning_rate)

    def extra_repr(self) -> str:
        bits = "" if self.weight_bits is None else f", weight_bits={self.weight_bits}"
        return (f"n_kc={self.n_kc}, learning_rate={self.learning_rate}{bits}, "
                f"n_learned={self.n_learned}")
