"""Encoders y = f_W(x): FlyHash, conventional LSH and perfect memory (the paper's §2.2).

All take x of shape (B, N_PN) or (N_PN,), uint8 or floating, as a torch tensor or a numpy array,
and return codes with the same leading shape: torch.bool (B, N_KC) for the hashes, float32
(B, N_PN) for perfect memory. A 1-D input gives a 1-D code.

Example:
    >>> import numpy as np
    >>> enc = FlyHash(n_pn=726, n_kc=2000, kappa=0.05, seed=0)
    >>> y = enc(np.random.default_rng(0).integers(0, 256, (2, 726), dtype=np.uint8))
    >>> y.shape, y.dtype, y.sum(1).tolist()
    (torch.Size([2, 2000]), torch.bool, [100, 100])
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from mbnav.config import check_int, check_kappa, check_real, fail
from mbnav.models._validate import as_pixels
from mbnav.models.kwta import kwta, tie_priority
from mbnav.models.projections import DenseGaussianProjection, SparseBinaryProjection


def _float_tensor(x: np.ndarray) -> torch.Tensor:
    """(B, N_PN) numpy uint8/float → float32 torch tensor (shares memory when already float32)."""
    t = torch.from_numpy(np.ascontiguousarray(x))
    return t if t.dtype == torch.float32 else t.to(torch.float32)


class FlyHash(nn.Module):
    """Sparse binary expansion then k-winners-take-all (Dasgupta et al. 2017).

        y = kWTA_k(W·x),   W_ji ~ Bernoulli(θ) i.i.d.,   θ = fan_in / N_PN,   k = round(κ·N_KC)

    Each KC's fan-in is random, Binomial(N_PN, θ), with mean ``fan_in``. k uses Python's
    ``round`` (half to even: κ·N_KC = 16.5 gives k = 16). Every code has exactly k ones; ties at
    the k-th activation go to the KC with the higher fixed random priority (see
    :mod:`mbnav.models.kwta`). W (CSR buffers) and the priorities come from two streams of
    ``numpy.random.default_rng([seed, stream])``, so the same seed gives bit-identical W in any
    process, and bit-identical codes for uint8 (or integer-valued) input, whose sums are exact.
    Non-integer float input is summed in float32; two machines with different CPU kernels could
    differ in the last bit of an activation, which changes a code only at an exact tie.
    """

    binary = True

    def __init__(self, n_pn: int, n_kc: int, kappa: float = 0.1, fan_in: float = 10.0,
                 seed: int = 0):
        super().__init__()
        self.n_pn = check_int("n_pn", n_pn, 1)
        self.n_kc = self.n_out = check_int("n_kc", n_kc, 1)
        self.kappa, self.k = check_kappa(kappa, self.n_kc)
        self.fan_in = check_real("fan_in", fan_in, 1.0, float(self.n_pn), low_open=False,
                                 high_open=False)
        self.seed = check_int("seed", seed, 0)
        theta = self.fan_in / self.n_pn
        self.projection = SparseBinaryProjection(self.n_pn, self.n_kc, theta,
                                                 np.random.default_rng([self.seed, 0]))
        prio = tie_priority(self.n_kc, np.random.default_rng([self.seed, 1]))
        self.register_buffer("priority", torch.from_numpy(prio))

    @property
    def theta(self) -> float:
        """Connection probability θ = fan_in / N_PN."""
        return self.fan_in / self.n_pn

    def _activations(self, arr: np.ndarray) -> np.ndarray:
        """(B, N_KC) activations of validated pixels: int32 for a few uint8 inputs (compiled
        kernel), else float32 (embedding-bag); both exact for uint8."""
        a = self.projection.integer_sums(arr)
        return a if a is not None else self.projection(_float_tensor(arr)).numpy()

    def activations(self, x) -> torch.Tensor:
        """a = W·x, (B, N_KC) float32 (before k-WTA)."""
        arr, _ = as_pixels(x, self.n_pn)
        return torch.from_numpy(self._activations(arr).astype(np.float32, copy=False))

    def forward(self, x) -> torch.Tensor:
        arr, was_1d = as_pixels(x, self.n_pn)
        prio = self.priority.numpy()
        y = self.projection.codes(arr, self.k, prio)  # a few uint8 images: one fused kernel
        if y is None:
            y = self.reference_codes(arr)
        y = torch.from_numpy(y)
        return y[0] if was_1d else y

    def packed_novelty(self, arr: np.ndarray, stored: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray] | None:
        """(packed codes (B, words) uint64, novelties (B,) float32) of validated pixels ``arr``:
        the codes of :meth:`forward` packed as :func:`mbnav.models.distances.pack_bits` packs,
        and their least Hamming distance to the packed codes ``stored`` (M, words) uint64, in
        one compiled call; None where :meth:`forward` would not use the fused kernel."""
        return self.projection.novelty(arr, self.k, self.priority.numpy(), stored)

    def reference_codes(self, arr: np.ndarray) -> np.ndarray:
        """(B, N_KC) bool codes of validated pixels ``arr`` (B, N_PN) by the plain path:
        embedding-bag sums, then :func:`mbnav.models.kwta.kwta`. The fused kernel that
        :meth:`forward` uses for a few uint8 images gives the same bits (tests check it)."""
        a = self.projection(_float_tensor(arr)).numpy()
        return kwta(a, self.k, self.priority.numpy(), integer=arr.dtype == np.uint8)

    def to_dense(self) -> torch.Tensor:
        """W as a dense (N_KC, N_PN) float32 0/1 matrix (inspection only)."""
        return self.projection.to_dense()

    def weight_bits(self) -> int:
        """Bits of W as the paper counts it (Table 1): one bit per entry, N_PN·N_KC."""
        return self.n_pn * self.n_kc

    def extra_repr(self) -> str:
        return f"n_pn={self.n_pn}, n_kc={self.n_kc}, kappa={self.kappa}, fan_in={self.fan_in}"


class LSH(nn.Module):
    """Conventional sign random projection (Indyk & Motwani 1998; Charikar 2002).

        y = H(W·x),   W_ji ~ N(0, 1) i.i.d.,   H(a) = 1 if a > 0 else 0

    About half the bits are set on generic inputs (κ = 0.5). W is a float32 (N_KC, N_PN) buffer
    drawn by ``torch.Generator().manual_seed(seed)``.

    W·x is a float32 product from the BLAS (oneMKL in PyTorch's x86 wheels), which picks its
    kernel, and so its order of additions, by CPU: an entry within rounding of 0 can change sign
    from one machine to another, and a closed-loop trial then parts from there (more often the
    more KCs). ``exact_signs=True`` (the default) takes the sign of the exact product instead,
    the same on every machine: for a few uint8 inputs (the closed loop's left/right pair, up to
    8) one compiled pass over W rounded to int8 with a rigorous bound per row
    (:meth:`mbnav.models.projections.DenseGaussianProjection.signs`; the MB step takes
    0.25–0.4x the float32 product's time at 4000–32,000 KCs, benchmarks/bench_lsh.py), for
    other inputs the float32 product and an exact recount of the entries within its error bound
    (:func:`mbnav.models.projections.exact_positive`). Both give the exact product's signs, so
    the codes do not depend on the path either. ``exact_signs=False`` keeps the float32
    product's signs, which the results pages computed before this default were computed with.
    """

    binary = True
    kappa = 0.5

    def __init__(self, n_pn: int, n_kc: int, seed: int = 0, exact_signs: bool = True):
        super().__init__()
        self.n_pn = check_int("n_pn", n_pn, 1)
        self.n_kc = self.n_out = check_int("n_kc", n_kc, 1)
        self.seed = check_int("seed", seed, 0)
        if not isinstance(exact_signs, (bool, np.bool_)):
            raise fail("exact_signs", exact_signs, "true or false")
        self.exact_signs = bool(exact_signs)
        self.projection = DenseGaussianProjection(self.n_pn, self.n_kc, self.seed)

    def forward(self, x) -> torch.Tensor:
        arr, was_1d = as_pixels(x, self.n_pn)
        y = self.projection.signs(arr) if self.exact_signs else None  # a few uint8 inputs
        if y is not None:
            y = torch.from_numpy(y)
        else:
            xt = _float_tensor(arr)
            a = self.projection(xt)
            y = self.projection.exact_positive(xt, a) if self.exact_signs else a > 0
        return y[0] if was_1d else y  # (B, N_KC) bool

    def to_dense(self) -> torch.Tensor:
        return self.projection.to_dense()

    def weight_bits(self) -> int:
        """Bits of W as the paper counts it (Table 1): 64 bits per real entry, 64·N_PN·N_KC."""
        return 64 * self.n_pn * self.n_kc

    def extra_repr(self) -> str:
        extra = "" if self.exact_signs else ", exact_signs=False"
        return f"n_pn={self.n_pn}, n_kc={self.n_kc}{extra}"


class PerfectMemory(nn.Module):
    """Identity encoder, y = x: the codes are the pixels, as float32 (B, N_PN)."""

    binary = False
    kappa = None

    def __init__(self, n_pn: int):
        super().__init__()
        self.n_pn = self.n_out = check_int("n_pn", n_pn, 1)

    def forward(self, x) -> torch.Tensor:
        arr, was_1d = as_pixels(x, self.n_pn)
        y = torch.from_numpy(np.array(arr, dtype=np.float32))  # a copy: never alias the caller
        return y[0] if was_1d else y

    def weight_bits(self) -> int:
        """Perfect memory has no W: 0 bits."""
        return 0

    def extra_repr(self) -> str:
        return f"n_pn={self.n_pn}"
