"""Distances between query codes (B, n) and stored items (M, n), returned as (B, M) float64.

    hamming    D(q, m) = Σ_j [q_j ≠ m_j]                  (binary codes, bit-packed, popcount)
    euclidean  D(q, m) = ‖q − m‖₂
    l1         D(q, m) = ‖q − m‖₁
    cosine     D(q, m) = 1 − q·m / (‖q‖‖m‖) = ½‖q/‖q‖ − m/‖m‖‖²

Cosine distance of a zero vector: 0 to another zero vector, 1 to any non-zero vector (its cosine
is taken as 0). Euclidean and L1 use exact differences (``torch.cdist`` without the matmul
shortcut), so a stored item is at distance exactly 0 from itself; cosine uses the normalised
difference for the same reason.
"""

from __future__ import annotations

import numpy as np
import torch

from mbnav.config import fail
from mbnav.models import kernels

METRICS = ("euclidean", "l1", "cosine", "hamming")


def pack_bits(codes: np.ndarray) -> np.ndarray:
    """(B, n) bool → (B, ceil(n/64)) uint64, zero-padded; popcount of XOR = Hamming distance."""
    packed = np.packbits(codes, axis=1)  # (B, ceil(n/8)) uint8
    if packed.shape[1] % 8:
        wide = np.zeros((packed.shape[0], -(-packed.shape[1] // 8) * 8), np.uint8)
        wide[:, :packed.shape[1]] = packed
        packed = wide
    return np.ascontiguousarray(packed).view(np.uint64)


def unpack_bits(packed: np.ndarray, n: int) -> np.ndarray:
    """Inverse of :func:`pack_bits`: (B, words) uint64 → (B, n) bool."""
    return np.unpackbits(packed.view(np.uint8), axis=1, count=n).astype(bool)


def hamming_packed(q: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Hamming distances (B, M) float64 between packed codes q (B, W) and m (M, W), both uint64:
    popcount of XOR, summed over the words (a compiled loop, :func:`mbnav.models.kernels.hamming`,
    with no (B, M, W) temporary)."""
    out = np.empty((q.shape[0], m.shape[0]), dtype=np.float64)
    kernels.hamming(np.ascontiguousarray(q, dtype=np.uint64),
                    np.ascontiguousarray(m, dtype=np.uint64), out)
    return out


def _normalise(v: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    norm = v.norm(dim=1, keepdim=True)
    zero = norm[:, 0] == 0
    return v / torch.where(norm == 0, torch.ones_like(norm), norm), zero


def dense_distance(q: np.ndarray, m: np.ndarray, metric: str) -> np.ndarray:
    """(B, M) float64 distances between real vectors q (B, n) and m (M, n)."""
    qt = torch.from_numpy(np.asarray(q, dtype=np.float64))
    mt = torch.from_numpy(np.asarray(m, dtype=np.float64))
    mode = "donot_use_mm_for_euclid_dist"
    if metric == "euclidean":
        d = torch.cdist(qt, mt, p=2.0, compute_mode=mode)
    elif metric == "l1":
        d = torch.cdist(qt, mt, p=1.0)
    elif metric == "cosine":
        u, uz = _normalise(qt)
        v, vz = _normalise(mt)
        d = 0.5 * torch.cdist(u, v, p=2.0, compute_mode=mode) ** 2
        one_zero = uz[:, None] ^ vz[None, :]
        d = torch.where(one_zero, torch.ones_like(d), d).clamp_(0.0, 2.0)
    else:
        raise fail("metric", metric, "one of euclidean, l1, cosine")
    return d.numpy()
