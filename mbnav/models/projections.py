"""Fixed PN→KC projections: sparse binary (FlyHash) and dense Gaussian (LSH).

Both map x (B, N_PN) to activations a = W·x (B, N_KC), with W (N_KC, N_PN) fixed at construction
and held in registered buffers (never Parameters). Same seed → bit-identical W in any process.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn


def bernoulli_csr(n_rows: int, n_cols: int, theta: float, rng: np.random.Generator
                  ) -> tuple[np.ndarray, np.ndarray]:
    """CSR (indptr, indices) of a (n_rows, n_cols) matrix with i.i.d. Bernoulli(θ) entries.

    The positions of the ones in the row-major flattened matrix form a Bernoulli process, so the
    gaps between consecutive ones are i.i.d. Geometric(θ): drawing ~θ·n_rows·n_cols gaps is exact
    and costs far less than n_rows·n_cols uniforms. Row fan-in is then Binomial(n_cols, θ).
    """
    total = n_rows * n_cols
    expected = theta * total
    chunk = int(expected + 6.0 * np.sqrt(expected) + 64)
    ends, last = [], -1
    while last < total - 1:
        pos = last + np.cumsum(rng.geometric(theta, size=chunk), dtype=np.int64)
        ends.append(pos)
        last = int(pos[-1])
    pos = np.concatenate(ends)
    pos = pos[pos < total]
    rows = pos // n_cols
    indices = (pos - rows * n_cols).astype(np.int32)  # sorted within each row
    indptr = np.zeros(n_rows + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n_rows), out=indptr[1:])
    if indptr[-1] >= 2**31:
        raise ValueError(f"n_kc*fan_in={indptr[-1]} is invalid: must be < 2**31 connections")
    return indptr.astype(np.int32), indices


class SparseBinaryProjection(nn.Module):
    """a_j = Σ_i W_ji x_i with W_ji ~ Bernoulli(θ) i.i.d., stored in CSR form.

    Buffers: ``indices`` (nnz,) int32 column (PN) indices, ``indptr`` (N_KC + 1,) int32 row
    offsets. The hot path is ``F.embedding_bag(mode='sum')`` over the CSR rows: each KC's bag
    sums the pixels of its fan-in, for the whole batch at once. With uint8 pixels and fan-in below
    65,000 the float32 sums are exact integers.
    """

    def __init__(self, n_pn: int, n_kc: int, theta: float, rng: np.random.Generator):
        super().__init__()
        self.n_pn, self.n_kc = n_pn, n_kc
        indptr, indices = bernoulli_csr(n_kc, n_pn, theta, rng)
        self.register_buffer("indptr", torch.from_numpy(indptr))
        self.register_buffer("indices", torch.from_numpy(indices))

    @property
    def fan_in(self) -> torch.Tensor:
        """(N_KC,) int number of PNs feeding each KC."""
        return self.indptr[1:] - self.indptr[:-1]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, N_PN) float32 → a (B, N_KC) float32."""
        table = x.t().contiguous()  # (N_PN, B): one "embedding" row per PN
        a = F.embedding_bag(self.indices, table, self.indptr, mode="sum",
                            include_last_offset=True)  # (N_KC, B)
        return a.t().contiguous()  # (B, N_KC), row-major for the k-WTA that follows

    def to_dense(self) -> torch.Tensor:
        """W as a dense (N_KC, N_PN) float32 0/1 matrix, for inspection only."""
        rows = torch.repeat_interleave(torch.arange(self.n_kc), self.fan_in.long())
        w = torch.zeros(self.n_kc, self.n_pn)
        w[rows, self.indices.long()] = 1.0
        return w


class DenseGaussianProjection(nn.Module):
    """a = W·x with W_ji ~ N(0, 1) i.i.d., a float32 (N_KC, N_PN) buffer drawn by a seeded
    ``torch.Generator``."""

    def __init__(self, n_pn: int, n_kc: int, seed: int):
        super().__init__()
        self.n_pn, self.n_kc = n_pn, n_kc
        gen = torch.Generator().manual_seed(seed)
        self.register_buffer("weight", torch.randn(n_kc, n_pn, generator=gen))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, N_PN) float32 → a (B, N_KC) float32."""
        return x @ self.weight.t()

    def to_dense(self) -> torch.Tensor:
        return self.weight.clone()
