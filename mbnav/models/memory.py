"""Explicit visual memory: store every learned code, novelty = distance to the nearest one.

    d(y) = min_{m ∈ M} D(y, m)        (the paper's Eq. 2)

Binary codes are stored bit-packed (uint64 words) and compared by popcount of XOR; real codes
(perfect memory's pixels) are stored as float32 rows. With ``codec`` (``exact_k``, ``golomb``,
``index_list``: :mod:`mbnav.models.codecs`) each binary code is kept as its compressed byte
string; novelty then runs on a decoded cache (M·⌈n/64⌉·8 bytes, built once on the first novelty
after a learn or a load), so it costs the same per step as without a codec, and the novelties
are bit-identical.

The learned state is in buffers, so ``state_dict()`` / ``load_state_dict()`` save and restore it
like any torch module: ``store`` (packed bits as uint8 rows, float32 rows, or the concatenated
byte strings), ``offsets`` (where each byte string starts; codecs only) and ``width`` (n).

Example:
    >>> import torch
    >>> mem = StoredMemory()
    >>> mem.learn(torch.tensor([[True, False, True], [False, False, True]]))
    >>> mem.novelty(torch.tensor([[True, True, True]])).tolist()
    [1.0]
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from mbnav import theory
from mbnav.config import fail
from mbnav.models._validate import as_codes
from mbnav.models.codecs import check_codec_name, make_codec
from mbnav.models.distances import (
    METRICS,
    dense_distance,
    hamming_packed,
    pack_bits,
    unpack_bits,
)
from mbnav.models.protocols import require_learned


class StoredMemory(nn.Module):
    """Stored-memory readout.

    ``metric``: "auto" (the paper's choice: Hamming for binary codes, Euclidean for pixels),
    "euclidean", "l1", "cosine" (1 − cos, see :mod:`mbnav.models.distances`) or "hamming"
    (binary codes only). Non-Hamming metrics on binary codes treat the bits as 0/1 reals.
    ``codec``: "none" (default), or a codec of :mod:`mbnav.models.codecs` for binary codes.

    ``size_bits()`` counts what is stored uncompressed: n_items·N_KC bits for binary codes;
    n_items·N_PN·8 for real codes, since the paper counts pixels as uint8 (Table 1).
    ``compressed_bits()`` is the measured size of the byte strings (None without a codec).
    """

    def __init__(self, metric: str = "auto", codec: str = "none"):
        super().__init__()
        if metric not in ("auto", *METRICS):
            raise fail("metric", metric, "one of auto, euclidean, l1, cosine, hamming")
        self.metric = metric
        self.codec = check_codec_name(codec)
        self._codec = None
        self.register_buffer("store", torch.zeros(0, dtype=torch.uint8))
        self.register_buffer("offsets", torch.zeros(0, dtype=torch.int64))
        self.register_buffer("width", torch.zeros((), dtype=torch.int64))
        self.reset()

    def reset(self) -> None:
        """Forget every stored item (the code width and type are forgotten too)."""
        self.store = torch.zeros(0, dtype=torch.uint8)
        self.offsets = torch.zeros(0, dtype=torch.int64)
        self.width = torch.zeros((), dtype=torch.int64)
        self._cache: np.ndarray | None = None  # (M, words) uint64 or (M, n) float32
        self._hamming: tuple | None = None  # (store, metric, packed items or None)

    @property
    def n(self) -> int | None:
        return int(self.width) or None

    @property
    def compressed(self) -> bool:
        return self.offsets.numel() > 0

    @property
    def n_learned(self) -> int:
        if self.compressed:
            return self.offsets.numel() - 1
        return self.store.shape[0] if self.store.ndim == 2 else 0

    @property
    def binary(self) -> bool | None:
        return None if self.n is None else self.store.dtype == torch.uint8

    @property
    def resolved_metric(self) -> str | None:
        """The metric in use once the code type is known (None before the first learn)."""
        if self.binary is None or self.metric != "auto":
            return None if self.binary is None else self.metric
        return "hamming" if self.binary else "euclidean"

    def _blobs(self) -> list[bytes]:
        raw, off = self.store.numpy().tobytes(), self.offsets.tolist()
        return [raw[a:b] for a, b in zip(off[:-1], off[1:], strict=True)]

    def _coder(self):
        if self._codec is None or self._codec.n != self.n:
            self._codec = make_codec(self.codec, self.n)
        return self._codec

    def learn(self, codes) -> None:
        """Append codes (B, n) or (n,): bool, or uint8/float for pixels."""
        arr, _ = as_codes(codes, self.n, binary=self.binary)
        is_bool = arr.dtype == np.bool_
        if self.metric == "hamming" and not is_bool:
            raise fail("codes.dtype", str(arr.dtype), "bool when metric='hamming'")
        if self.codec != "none" and not is_bool:
            raise fail("codec", self.codec, "none for non-binary codes (pixels)")
        old = self._blobs() if self.compressed else None
        self.width = torch.tensor(arr.shape[1], dtype=torch.int64)
        if self.codec != "none":
            blobs = (old or []) + self._coder().encode_many(arr)
            lengths = np.array([0] + [len(b) for b in blobs], dtype=np.int64)
            self.store = torch.frombuffer(bytearray(b"".join(blobs)), dtype=torch.uint8)
            self.offsets = torch.from_numpy(np.cumsum(lengths))
        else:
            new = pack_bits(arr).view(np.uint8) if is_bool else np.array(arr, np.float32)
            prev = self.store.numpy() if self.store.ndim == 2 else new[:0]
            self.store = torch.from_numpy(np.concatenate([prev, new], axis=0))
        self._cache = None

    def items(self) -> np.ndarray:
        """All stored items, decoded: (M, words) uint64 packed bits, or (M, n) float32."""
        require_learned(self.n_learned)
        if self._cache is None:
            if self.compressed:
                self._cache = pack_bits(self._coder().decode_many(self._blobs()))
            elif self.binary:
                self._cache = np.ascontiguousarray(self.store.numpy()).view(np.uint64)
            else:
                self._cache = self.store.numpy()
        return self._cache

    def hamming_items(self) -> np.ndarray | None:
        """The stored codes packed (M, words) uint64 when novelty is the Hamming distance
        (binary codes, metric auto or hamming), else None (also before the first learn). Kept
        until the next learn, reset or load, so a caller may poll it every step."""
        memo = self._hamming
        if memo is None or memo[0] is not self.store or memo[1] != self.metric:
            ok = self.n_learned > 0 and self.resolved_metric == "hamming"
            memo = self._hamming = (self.store, self.metric, self.items() if ok else None)
        return memo[2]

    def _check_query(self, codes) -> tuple[np.ndarray, bool]:
        require_learned(self.n_learned)
        return as_codes(codes, self.n, binary=self.binary)

    def _distances(self, arr: np.ndarray) -> np.ndarray:
        metric, items = self.resolved_metric, self.items()
        if metric == "hamming":
            return hamming_packed(pack_bits(arr), items)
        if self.binary:  # a real-valued metric on 0/1 codes
            return dense_distance(arr.astype(np.float64), unpack_bits(items, self.n), metric)
        return dense_distance(arr, items, metric)

    def distances(self, codes) -> np.ndarray:
        """(B, M) float64 distances from each query to each stored item."""
        arr, _ = self._check_query(codes)
        return self._distances(arr)

    def novelty(self, codes) -> torch.Tensor:
        """d = min over stored items of D(code, item): (B,) float32 (0-d for a 1-D code)."""
        arr, was_1d = self._check_query(codes)
        d = torch.from_numpy(self._distances(arr).min(axis=1).astype(np.float32))
        return d[0] if was_1d else d

    def size_bits(self) -> int:
        """Bits stored uncompressed: n_items·n (binary) or n_items·n·8 (pixels, as uint8)."""
        if self.n_learned == 0:
            return 0
        return self.n_learned * self.n * (1 if self.binary else 8)

    def compressed_bits(self) -> int | None:
        """Measured bits of the compressed byte strings (headers and checksums included);
        None without a codec."""
        if self.codec == "none":
            return None
        return 8 * self.store.numel() if self.compressed else 0

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        for name in ("store", "offsets", "width"):  # stored sizes vary: take the saved tensors
            if prefix + name in state_dict:
                saved = state_dict[prefix + name]
                setattr(self, name, torch.empty_like(saved, device=self.width.device))
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)
        if self.compressed and self.codec == "none":
            raise fail("codec", "none", "the codec of the saved items (they are compressed)")
        self._cache = self._hamming = None

    def check_encoder(self, encoder) -> None:
        """Hamming distance needs binary codes (the Readout protocol)."""
        if self.metric == "hamming" and not encoder.binary:
            raise fail("readout.metric", "hamming", "a real metric (auto, euclidean, l1, cosine) "
                       f"for the non-binary encoder {type(encoder).__name__}")
        if self.codec != "none" and not encoder.binary:
            raise fail("readout.codec", self.codec,
                       f"none for the non-binary encoder {type(encoder).__name__}")

    def entropy_bound_bits(self, encoder) -> float:
        """n_items·N_KC·H(κ) for stored hashes (i.i.d. Bernoulli(κ) bits); the raw size for
        real codes (no bound claimed)."""
        if encoder.binary:
            return self.n_learned * encoder.n_out * theory.entropy(encoder.kappa)
        return float(self.size_bits())

    def extra_repr(self) -> str:
        return f"metric={self.metric!r}, codec={self.codec!r}, n_learned={self.n_learned}"
