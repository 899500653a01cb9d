"""An encoder and a readout of one's own, for ``python -m mbnav.run`` (docs/own_model.md).

Copy this file and conf/ into the folder you run from (or put that folder on PYTHONPATH), then:

    python -m mbnav.run encoder=perfect encoder._target_=mymodel.RandomProjection +encoder.n_kc=2000
    python -m mbnav.run hydra.searchpath=[file://conf] encoder=random_projection readout=nearest

Each class has the members of its protocol (mbnav.models.Encoder, mbnav.models.Readout); the
config keys are its constructor's arguments, and mbnav fills in ``n_pn``, ``seed`` and the
readout's ``n_kc`` when the constructor takes them.
"""

import numpy as np
import torch
from torch import nn

from mbnav.models.protocols import require_learned


class RandomProjection(nn.Module):
    """Binary codes: the k = kappa * n_kc largest of n_kc Gaussian projections of the view minus
    its mean (a dense cousin of FlyHash)."""

    binary = True

    def __init__(self, n_pn: int, n_kc: int = 2000, kappa: float = 0.1, seed: int = 0):
        super().__init__()
        self.n_pn, self.n_out, self.kappa = n_pn, n_kc, kappa
        self.k = max(1, round(kappa * n_kc))
        g = torch.Generator().manual_seed(seed)
        self.register_buffer("w", torch.randn(n_kc, n_pn, generator=g))

    def forward(self, x) -> torch.Tensor:            # x: (B, n_pn) or (n_pn,) uint8 pixels
        x = torch.as_tensor(np.asarray(x), dtype=torch.float32)
        v = x.reshape(-1, self.n_pn)
        top = ((v - v.mean(1, keepdim=True)) @ self.w.T).topk(self.k, dim=1).indices
        codes = torch.zeros(len(v), self.n_out, dtype=torch.bool).scatter_(1, top, True)
        return codes if x.ndim == 2 else codes[0]

    def weight_bits(self) -> int:                    # W as 32-bit floats
        return 32 * self.n_out * self.n_pn


class MeanOfNearest:
    """Novelty = mean distance (Hamming for bool codes, Euclidean otherwise) to the k nearest
    stored codes; every learned code is kept."""

    def __init__(self, k: int = 2):
        self.k = k
        self.reset()

    def reset(self) -> None:
        self.items, self.n_learned = None, 0

    def learn(self, codes) -> None:
        c = torch.as_tensor(codes).reshape(-1, codes.shape[-1])
        self.items = c if self.items is None else torch.cat([self.items, c])
        self.n_learned = len(self.items)

    def novelty(self, codes) -> torch.Tensor:
        require_learned(self.n_learned)
        c = torch.as_tensor(codes)
        d = torch.cdist(c.reshape(-1, c.shape[-1]).float(), self.items.float(),
                        p=0 if self.items.dtype == torch.bool else 2)
        d = d.topk(min(self.k, self.n_learned), dim=1, largest=False).values.mean(1)
        return d if c.ndim == 2 else d[0]

    def size_bits(self) -> int:                      # 1 bit a bool, 32 a float
        if self.items is None:
            return 0
        return self.items.numel() * (1 if self.items.dtype == torch.bool else 32)

    def check_encoder(self, encoder) -> None:        # it reads any codes
        pass

    def entropy_bound_bits(self, encoder) -> float:  # no bound claimed: the raw size
        return float(self.size_bits())
