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

    - ``F.embedding_bag(mode='sum')``: each KC's bag sums the pixels of its fan-in, for the whole
      batch in one pass over the indices (its cost hardly grows with the batch);
    - for a few integer-valued inputs (the closed loop's left/right pair), one sparse
      matrix-vector product per input (``torch.mv`` on a CSR view of the same buffers), about
      4× cheaper per input than one embedding-bag pass.

    With integer inputs and partial sums below 2^24 (uint8 pixels: fan-in < 65,000) both give
    exact integer float32 sums, so a code never depends on the batch it came in. Non-integer
    inputs always take the embedding-bag path.
    """

    SMALL_BATCH = 4  # at most this many integer inputs → one sparse mat-vec each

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

    def _csr(self) -> tuple[torch.Tensor | None, bool]:
        """(W as a sparse CSR tensor sharing the buffers, whether uint8 sums stay exact), built
        once per set of buffers."""
        key = tuple((t.data_ptr(), t.numel(), t._version) for t in (self.indptr, self.indices))
        if self._csr_cache is None or self._csr_cache[0] != key:
            w, exact = None, False
            if self.indices.numel() > 0:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", UserWarning)  # "sparse CSR support is beta"
                    w = torch.sparse_csr_tensor(self.indptr, self.indices,
                                                torch.ones(self.indices.numel()),
                                                size=(self.n_kc, self.n_pn),
                                                check_invariants=False)
                exact = 255 * int(self.fan_in.max()) < 2**24
            self._csr_cache = (key, w, exact)
        return self._csr_cache[1], self._csr_cache[2]

    def forward(self, x: torch.Tensor, integer_valued: bool = False) -> torch.Tensor:
        """x (B, N_PN) float32 → a (B, N_KC) float32. ``integer_valued``: the caller vouches
        that every x is an integer in [0, 255] (uint8 input), which allows the mat-vec path."""
        if integer_valued and x.shape[0] <= self.SMALL_BATCH:
            w, exact = self._csr()
        else:
            w, exact = None, False
        if exact:
            out = torch.empty(x.shape[0], self.n_kc)
            for b in range(x.shape[0]):
                torch.mv(w, x[b], out=out[b])
            return out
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
