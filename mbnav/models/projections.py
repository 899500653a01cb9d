"""Fixed PN→KC projections: sparse binary (FlyHash) and dense Gaussian (LSH).

Both map x (B, N_PN) to activations a = W·x (B, N_KC), with W (N_KC, N_PN) fixed at construction
and held in registered buffers (never Parameters). Same seed → bit-identical W in any process.
"""

from __future__ import annotations

import math
import threading

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from mbnav.config import fail
from mbnav.models import kernels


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
        raise fail("n_kc*fan_in", int(indptr[-1]), "< 2**31 connections")
    return indptr.astype(np.int32), indices


class SparseBinaryProjection(nn.Module):
    """a_j = Σ_i W_ji x_i with W_ji ~ Bernoulli(θ) i.i.d., stored in CSR form.

    Buffers: ``indices`` (nnz,) int32 column (PN) indices, ``indptr`` (N_KC + 1,) int32 row
    offsets. Two exact kernels over the same CSR arrays:

    - ``F.embedding_bag(mode='sum')`` (:meth:`forward`): each KC's bag sums the pixels of its
      fan-in, for the whole batch in one pass over the indices (its cost hardly grows with B);
    - for a few uint8 inputs (the closed loop's left/right pair), the compiled kernels of
      :mod:`mbnav.models.kernels` (:meth:`integer_sums`, :meth:`codes`, :meth:`novelty`): two
      images per pass over the indices, exact integer sums, for :meth:`codes` the k-WTA fused
      in, and for :meth:`novelty` the packing and the Hamming novelty too. They share scratch
      buffers, kept between calls (under a lock: the kernels release the GIL).

    Both give exact integer sums for uint8 pixels, so a code never depends on the batch it
    came in. Non-integer inputs always take the embedding-bag path.
    """

    SMALL_BATCH = 8  # at most this many uint8 inputs → the compiled kernels, two images a pass

    def __init__(self, n_pn: int, n_kc: int, theta: float, rng: np.random.Generator):
        super().__init__()
        self.n_pn, self.n_kc = n_pn, n_kc
        indptr, indices = bernoulli_csr(n_kc, n_pn, theta, rng)
        self.register_buffer("indptr", torch.from_numpy(indptr))
        self.register_buffer("indices", torch.from_numpy(indices))
        self._step_cache: tuple | None = None
        self._step_lock = threading.Lock()

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_step_cache"] = None  # derived arrays and scratch: rebuilt on use
        del state["_step_lock"]
        return state

    def __setstate__(self, state: dict) -> None:
        super().__setstate__(state)
        self._step_lock = threading.Lock()

    @property
    def fan_in(self) -> torch.Tensor:
        """(N_KC,) int number of PNs feeding each KC."""
        return self.indptr[1:] - self.indptr[:-1]

    def _small(self, x: np.ndarray) -> bool:
        return (x.dtype == np.uint8 and x.shape[0] <= self.SMALL_BATCH
                and x.shape[1] == self.n_pn <= 1 << 15)

    def integer_sums(self, x: np.ndarray) -> np.ndarray | None:
        """Exact (B, N_KC) int32 activations of a few uint8 inputs ``x`` (B, N_PN), two images
        per pass; None when B > SMALL_BATCH, x is not uint8 or N_PN > 2**15."""
        if not self._small(x):
            return None
        out = np.empty((x.shape[0], self.n_kc), np.int32)
        code, nonempty, scratch = self._step_arrays()
        with self._step_lock:  # the scratch is shared; the kernel releases the GIL
            kernels.flyhash_sums(np.ascontiguousarray(x), code, nonempty, *scratch[:3], out)
        return out

    def codes(self, x: np.ndarray, k: int, priority: np.ndarray) -> np.ndarray | None:
        """(B, N_KC) bool kWTA_k(W·x) of a few uint8 inputs, ties to the higher ``priority``
        (int32, distinct), in one compiled pass; None when :meth:`integer_sums` would be."""
        if not self._small(x):
            return None
        out = np.empty((x.shape[0], self.n_kc), np.bool_)
        code, nonempty, scratch = self._step_arrays()
        with self._step_lock:
            kernels.flyhash_codes(np.ascontiguousarray(x), code, nonempty, k,
                                  np.ascontiguousarray(priority, dtype=np.int32), *scratch[:3],
                                  out)
        return out

    def _step_arrays(self) -> tuple:
        """(code, nonempty, scratch) for :func:`mbnav.models.kernels.flyhash_novelty`, built once
        per set of buffers: code (nnz,) uint16 = PN index | 2**15 on each row's last entry,
        nonempty (N_KC,) uint8 = fan-in > 0; scratch = xp (2**15 + N_PN,) uint64, last
        (N_KC + 1,) uint64, a (2, N_KC) int16 (int32 when 255·max fan-in ≥ 2**15), hist
        (2, 255·max fan-in + 1) int32, tied (N_KC,) int64, mask (64·⌈N_KC/64⌉,) uint8 (its
        tail stays 0). Small, to stay in cache."""
        ptr, ind = self.indptr, self.indices
        key = (ptr, ind, ptr._version, ind._version)
        old = self._step_cache
        if (old is None or old[0][0] is not ptr or old[0][1] is not ind
                or old[0][2:] != key[2:]):
            fan = self.fan_in.numpy().astype(np.int64)
            code = self.indices.numpy().astype(np.uint16)
            code[np.cumsum(fan)[fan > 0] - 1] |= np.uint16(1 << 15)
            n, top = self.n_kc, 255 * int(fan.max(initial=0))  # top: the largest activation
            scratch = (np.empty(2**15 + self.n_pn, np.uint64), np.empty(n + 1, np.uint64),
                       np.empty((2, n), np.int16 if top < 2**15 else np.int32),
                       np.empty((2, top + 1), np.int32), np.empty(n, np.int64),
                       np.zeros(-(-n // 64) * 64, np.uint8))
            self._step_cache = (key, code, (fan > 0).astype(np.uint8), scratch)
        return self._step_cache[1:]

    def novelty(self, x: np.ndarray, k: int, priority: np.ndarray, stored: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray] | None:
        """(packed codes (B, ⌈N_KC/64⌉) uint64, novelties (B,) float32) of a few uint8 inputs
        ``x`` (B, N_PN): kWTA_k(W·x) packed as :func:`mbnav.models.distances.pack_bits` packs,
        and the least Hamming distance to the packed ``stored`` codes (M, words) uint64, in one
        compiled call (:func:`mbnav.models.kernels.flyhash_novelty`) on scratch buffers kept
        between calls. None when :meth:`codes` would be."""
        if not self._small(x):
            return None
        words = -(-self.n_kc // 64)
        packed = np.empty((x.shape[0], words), np.uint64)
        nov = np.empty(x.shape[0], np.float32)
        code, nonempty, scratch = self._step_arrays()
        with self._step_lock:  # the scratch is shared; the kernel releases the GIL
            kernels.flyhash_novelty(np.ascontiguousarray(x), code, nonempty, k, priority, stored,
                                    *scratch, packed, nov)
        return packed, nov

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
    ``torch.Generator``.

    The signs [W·x > 0] of the exact product, the same on every machine, come two ways: for any
    input, :meth:`exact_positive` (a float32 product from the BLAS, then an exact recount of the
    entries within its error bound); for a few uint8 inputs (the closed loop's left/right pair),
    :meth:`signs`, one compiled pass over W rounded to int8 (:func:`mbnav.models.kernels.lsh_signs`)
    with a rigorous bound per row, about 4x fewer bytes than the float32 product reads. Both
    give the sign of the exact product, so their bits are equal (tests check it).
    """

    SMALL_BATCH = 8   # at most this many uint8 inputs → :meth:`signs`' compiled kernel
    MAX_PN = 1 << 16  # N_PN·128·255 < 2**31: the kernel's int32 sums are exact

    def __init__(self, n_pn: int, n_kc: int, seed: int):
        super().__init__()
        self.n_pn, self.n_kc = n_pn, n_kc
        gen = torch.Generator().manual_seed(seed)
        self.register_buffer("weight", torch.randn(n_kc, n_pn, generator=gen))
        self._sign_cache: tuple | None = None
        self._sign_lock = threading.Lock()
        self.last_counts = (0, 0, 0)  # see :meth:`signs`

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_sign_cache"] = None  # W's int8 planes: rebuilt on use
        state.pop("_sign_lock", None)
        return state

    def __setstate__(self, state: dict) -> None:
        super().__setstate__(state)
        self._sign_lock = threading.Lock()

    def _sign_arrays(self) -> tuple:
        """(weight, q1, q2, f1sum, f1err, f1norm, f2sum, f2err, f2norm) for
        :func:`mbnav.models.kernels.lsh_signs`, built once per W by
        :func:`mbnav.models.kernels.lsh_planes` (W's int8 plane, the int8 plane of its rounding
        error, and per row the sums, error bounds and norms of the rest); rebuilt when W
        changes (a load, an in-place edit)."""
        w = self.weight
        with self._sign_lock:
            old = self._sign_cache  # (W, its version, arrays): W kept alive, so `is` is safe
            if old is not None and old[0] is w and old[1] == w._version:
                return old[2]
            w32 = w.detach().contiguous().numpy()
            if not np.isfinite(w32).all():
                raise fail("projection.weight", "<contains NaN or inf>", "finite values")
            n_kc, n_pn = w32.shape
            arrays = (w32, np.empty((n_kc, n_pn), np.int8), np.empty((n_kc, n_pn), np.int8),
                      *(np.empty(n_kc) for _ in range(6)))
            kernels.lsh_planes(*arrays)
            self._sign_cache = (w, w._version, arrays)
            return arrays

    def signs(self, x: np.ndarray) -> np.ndarray | None:
        """(B, N_KC) bool [W·x > 0] of the exact product, for a few uint8 inputs ``x`` (B, N_PN)
        (B ≤ SMALL_BATCH, N_PN ≤ MAX_PN), by :func:`mbnav.models.kernels.lsh_signs`; the few
        entries it leaves open are summed by :func:`math.fsum` (exact sign). None for other
        inputs (then :meth:`exact_positive` applies). ``last_counts`` keeps how many entries of
        the call stage 1 left open: (decided by stage 2, by stage 3, by math.fsum)."""
        if not (x.dtype == np.uint8 and x.ndim == 2 and x.shape[0] <= self.SMALL_BATCH
                and x.shape[1] == self.n_pn <= self.MAX_PN):
            return None
        arrays = self._sign_arrays()
        x = np.ascontiguousarray(x)
        out = np.empty((x.shape[0], self.n_kc), np.bool_)
        left = np.empty(x.size // self.n_pn * self.n_kc, np.int64)
        counts = np.zeros(2, np.int64)
        n_left = kernels.lsh_signs(x, *arrays, out, left, counts)
        #: entries of the last call decided by stage 2, by stage 3, and left to math.fsum
        self.last_counts = (int(counts[0] - counts[1]), int(counts[1] - n_left), int(n_left))
        w64 = arrays[0]
        for flat in left[:n_left].tolist():
            b, r = divmod(flat, self.n_kc)
            out[b, r] = math.fsum((w64[r].astype(np.float64) * x[b]).tolist()) > 0
        return out

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """x (B, N_PN) float32 → a (B, N_KC) float32."""
        return x @ self.weight.t()

    def to_dense(self) -> torch.Tensor:
        return self.weight.clone()

    def exact_positive(self, x: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        """:func:`exact_positive` of this W, with its rows' norms kept until W changes."""
        key = (self.weight.data_ptr(), self.weight._version)  # loading W bumps the version
        if getattr(self, "_norms_key", None) != key:
            self._norms_key = key
            self._row_norms = torch.linalg.vector_norm(self.weight.double(), dim=1)
        return exact_positive(self.weight, x, a, self._row_norms)


#: Unit roundoff of float32 and of float64.
U32, U64 = 2.0 ** -24, 2.0 ** -53


def _gamma(n: int, u: float) -> float:
    """γ_n = n·u / (1 − n·u): the relative error bound of an n-term dot product."""
    return n * u / (1.0 - n * u)


def exact_positive(weight: torch.Tensor, x: torch.Tensor, a: torch.Tensor,
                   row_norms: torch.Tensor | None = None) -> torch.Tensor:
    """(B, N_KC) bool: whether the exact W·x is > 0, given a = W·x computed in float32.

    ``weight`` (N_KC, N_PN) and ``x`` (B, N_PN) are float32; ``a`` is their product from any
    float32 routine, in any order of additions, with or without fused multiply-adds (BLAS
    kernels differ between CPUs). Its error is at most γ_n·Σ_j |W_ij·x_j| ≤
    γ_n·‖W_i‖₂·‖x‖₂ (n = N_PN, u = 2⁻²⁴), so an entry farther from 0 than that bound already
    has the exact sign. The few others are summed again in float64, where a product of two
    float32 numbers is exact, and an entry still within float64's bound of 0 is summed by
    :func:`math.fsum`, which rounds correctly and so keeps the exact sign (and an exact 0).
    The result depends only on W and x: it is the same on every IEEE machine.
    """
    n = weight.shape[1]
    if row_norms is None:
        row_norms = torch.linalg.vector_norm(weight.double(), dim=1)
    x64 = x.double()
    scale = torch.linalg.vector_norm(x64, dim=1)[:, None] * row_norms[None, :] * (1 + 1e-9)
    positive = a > 0
    undecided = a.double().abs() <= _gamma(n, U32) * scale
    if not bool(undecided.any()):
        return positive
    b, i = torch.nonzero(undecided, as_tuple=True)
    products = weight[i].double() * x64[b]  # exact
    sums = products.sum(dim=1)
    decided = sums.abs() > _gamma(n, U64) * scale[b, i]
    positive[b, i] = torch.where(decided, sums > 0, torch.zeros_like(decided))
    for k in torch.nonzero(~decided).flatten().tolist():
        positive[b[k], i[k]] = math.fsum(products[k].tolist()) > 0
    return positive
