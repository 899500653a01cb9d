"""Bilateral MBONs: one mushroom-body output neuron per eye ("familiarity-taxis", Steinbeck et al.).

During training the left MBON learns the left fields and the right MBON the right fields of the
same snapshots; in a test each eye's novelty comes from its own MBON:

    w^L_j ← w^L_j·(1 − η)  for KCs active in a learned left field,   w^R likewise for the right
    d_L = Σ_j w^L_j·y^L_j,      d_R = Σ_j w^R_j·y^R_j

``inputs`` (the Readout protocol's optional member, :mod:`mbnav.models.protocols`) names the view
sets :func:`mbnav.nav.training.teach` hands to :meth:`learn`, as (field, heading offset in
degrees): which fields each MBON learns is part of what this readout is, so it stays here.
Queries come in (left, right) pairs: rows 0, 2, 4, ... of a batch are left fields (scored by the
left MBON), rows 1, 3, 5, ... right fields.

Example:
    >>> import torch
    >>> b = BilateralMBON(4)
    >>> b.learn(torch.tensor([[True, True, False, False]]),
    ...         torch.tensor([[False, False, True, True]]))
    >>> b.novelty(torch.tensor([[True, False, True, False], [True, False, True, False]])).tolist()
    [1.0, 1.0]
"""

from __future__ import annotations

import torch
from torch import nn

from mbnav import theory
from mbnav.config import fail
from mbnav.models._validate import as_codes
from mbnav.models.mbon import MBON


class BilateralMBON(nn.Module):
    """Two :class:`MBON` s (``left``, ``right``); memory 2·N_KC bits at η = 1 (2·32·N_KC else)."""

    inputs = (("left", 0.0), ("right", 0.0))   # learn(left fields, right fields)

    def __init__(self, n_kc: int, learning_rate: float = 1.0):
        super().__init__()
        self.left = MBON(n_kc, learning_rate)
        self.right = MBON(n_kc, learning_rate)
        self.n_kc, self.learning_rate = self.left.n_kc, self.left.learning_rate

    @property
    def n_learned(self) -> int:
        """Views learned per eye."""
        return self.left.n_learned

    def reset(self) -> None:
        self.left.reset()
        self.right.reset()

    def learn(self, left_codes, right_codes=None) -> None:
        """Left MBON learns ``left_codes`` (B, N_KC); right MBON ``right_codes`` (default: same)."""
        self.left.learn(left_codes)
        self.right.learn(left_codes if right_codes is None else right_codes)

    def novelty(self, codes) -> torch.Tensor:
        """(B,) float32 novelty of (left, right) pairs: even rows by ``left``, odd by ``right``."""
        arr, _ = as_codes(codes, self.n_kc, binary=True)
        if arr.shape[0] % 2:
            raise fail("codes.shape", tuple(arr.shape),
                       "(2k, n_kc): (left, right) pairs for a BilateralMBON")
        d = torch.empty(arr.shape[0])
        d[0::2] = self.left.novelty(arr[0::2])
        d[1::2] = self.right.novelty(arr[1::2])
        return d

    def memories(self) -> list[MBON]:
        """The MBONs whose zero novelty means "familiar" (both eyes)."""
        return [self.left, self.right]

    def check_encoder(self, encoder) -> None:
        """Both MBONs read the encoder's binary codes (the Readout protocol)."""
        self.left.check_encoder(encoder)

    def entropy_bound_bits(self, encoder) -> float:
        return 2 * theory.mbon_entropy_bits(self.n_kc, encoder.kappa, self.n_learned,
                                            self.learning_rate)

    def size_bits(self) -> int:
        return self.left.size_bits() + self.right.size_bits()

    def extra_repr(self) -> str:
        return f"n_kc={self.n_kc}, learning_rate={self.learning_rate}"
