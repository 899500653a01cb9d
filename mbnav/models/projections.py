"""Fixed PN→KC projections: sparse binary (FlyHash) and dense Gaussian (LSH).

Both map x (B, N_PN) to activations a = W·x (B, N_KC), with W (N_KC, N_PN) fixed at construction
and held in registered buffers (never Parameters). Same seed → bit-identical W in any process.
"""

from __future__ import annotations

import warnings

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
    offsets. Two exact kernels over the same CSR arrays:

    - ``F.embedding_bag(mode='sum')`` (:meth:`forward`): each KC's bag sums the pixels of its
      fan-in, for the whole batch in one pass over the indices (its cost hardly grows with B);
    - for a few uint8 inputs (the closed loop's left/right pair), :meth:`integer_sums`: two
      images share one float64 sparse mat-vec (``torch.mv`` on a CSR view of the same buffers)
      of the packed vector x₀ + 2¹⁶·x₁. Every partial sum is an integer below 2³¹ when each
      fan-in is at most 128 (255·128·(2¹⁶ + 1) < 2³¹), so the low and high 16 bits of the
      result are the two activations, exactly. About 3× cheaper per image than embedding-bag.

    Both give exact integer sums for uint8 pixels, so a code never depends on the batch it
    came in. Non-integer inputs always take the embedding-bag path.
    """

    SMALL_BATCH = 4  # at most this many uint8 inputs → packed mat-vecs, two images each
    PACK = 1 << 16   # x₀ + PACK·x₁
    MAX_PACKED_FAN_IN = 128

    def __init__(self, n_pn: int, n_kc: int, theta: float, rng: np.random.Generator):
        super().__init__()
        self.n_pn, self.n_kc = n_pn, n_kc
        indptr, indices = bernoulli_csr(n_kc, n_pn, theta, rng)
        self.register_buffer("indptr", torch.from_numpy(indptr))
        self.register_buffer("indices", torch.from_numpy(indices))
        self._csr_cache: tuple | None = None

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_csr_cache"] = None  # a derived view; sparse tensors cannot be deep-copied
        return state

    @property
    def fan_in(self) -> torch.Tensor:
        """(N_KC,) int number of PNs feeding each KC."""
        return self.indptr[1:] - self.indptr[:-1]

    def _packed_csr(self) -> torch.Tensor | None:
        """W as a float64 sparse CSR tensor sharing the index buffers, built once per set of
        buffers; None when the packing would not be exact (or W is empty)."""
        key = tuple((t.data_ptr(), t.numel(), t._version) for t in (self.indptr, self.indices))
        if self._csr_cache is None or self._csr_cache[0] != key:
            w = None
            if self.indices.numel() > 0 and int(self.fan_in.max()) <= self.MAX_PACKED_FAN_IN:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # "sparse CSR support is beta"
                    w = torch.sparse_csr_tensor(self.indptr, self.indices,
                                                torch.ones(self.indices.numel(),
                                                           dtype=torch.float64),
                                                size=(self.n_kc, self.n_pn),
                                                check_invariants=False)
            self._csr_cache = (key, w)
        return self._csr_cache[1]

    def integer_sums(self, x: np.ndarray) -> np.ndarray | None:
        """Exact (B, N_KC) int32 activations of a few uint8 inputs ``x`` (B, N_PN), two images
        per packed mat-vec; None when B > SMALL_BATCH or the packing is not exact for this W."""
        if x.dtype != np.uint8 or x.shape[0] > self.SMALL_BATCH:
            return None
        w = self._packed_csr()
        if w is None:
            return None
        out = np.empty((x.shape[0], self.n_kc), np.int32)
        xd = x.astype(np.float64)
        for b in range(0, x.shape[0], 2):
            v = xd[b] if b + 1 == x.shape[0] else xd[b] + self.PACK * xd[b + 1]
            s = torch.mv(w, torch.from_numpy(v)).numpy().astype(np.int32)  # (N_KC,)
            out[b] = s & (self.PACK - 1)
            if b + 1 < x.shape[0]:
                out[b + 1] = s >> 16
        return out

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, N_PN) float32 → a (B, N_KC) float32, by embedding-bag sums."""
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
