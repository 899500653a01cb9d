"""Lossless codecs for binary hashes, measured against the entropy bound N·H(κ).

    index_list  the paper's baseline: the active indices, uint16 (uint32 when n > 65,536),
                16·k bits
    exact_k     range coding with P(1) = (ones left)/(bits left): log2 C(n, k) bits plus under 2
                bytes, which is below n·H(k/n) (:mod:`mbnav.models.entropy_coding`)
    golomb      Golomb coding of the gaps between ones, the parameter chosen per code (two
                passes): for codes without a fixed k (LSH, noisy hashes); within about 1 % of
                n·H(k/n) for sparse codes; codes denser than 1/2 are coded by their zeros

Byte layout of every encoded code (all integers LEB128 varints unless said otherwise)::

    [codec id << 4 | flags] [n] [k = number of ones] [golomb only: m] [payload] [CRC-32, 4 bytes]

flags: PACKED (the payload is the packed bits, np.packbits, used when coding would not save at
least the coder's worst loss: dense codes such as κ = 0.5 or LSH cost n bits and the header says
so), INVERTED (golomb coded the zeros). The CRC-32 covers the header, the payload and the packed
bits of the *decoded* code, so decode checks both what it read and what it returns: a truncated
or corrupted string raises ValueError instead of decoding into a wrong hash (a random
corruption goes undetected with probability 2^-32; every burst of up to 32 bits is caught).
The header costs 1 + 3 + 2 bytes at n = 32,000, k = 1,600, plus 4 checksum bytes: 80 bits.

Example:
    >>> import numpy as np
    >>> code = np.zeros(1000, dtype=bool); code[[3, 50, 999]] = True
    >>> codec = make_codec("exact_k", 1000)
    >>> data = codec.encode(code)
    >>> len(data), bool((codec.decode(data) == code).all())
    (11, True)
"""

from __future__ import annotations

import math
import zlib

import numpy as np

from mbnav.config import check_int, fail, invalid
from mbnav.models import entropy_coding as ec
from mbnav.models._validate import to_numpy

PACKED, INVERTED = 1, 2
CHECKSUM_BYTES = 4


def _varint(v: int) -> bytes:
    out = bytearray()
    while True:
        byte, v = v & 0x7F, v >> 7
        out.append(byte | (0x80 if v else 0))
        if not v:
            return bytes(out)


def _read_varint(data: bytes, pos: int, end: int) -> tuple[int, int]:
    value, shift = 0, 0
    while pos < end and shift < 64:
        byte = data[pos]
        value |= (byte & 0x7F) << shift
        pos, shift = pos + 1, shift + 7
        if not byte & 0x80:
            return value, pos
    raise invalid("data", f"{len(data)} bytes", "must hold a whole header (truncated)",
                  as_typed=True)


class Codec:
    """Base class: ``Codec(n, k=None)`` codes (n,) bool arrays; with ``k`` every code must have
    exactly k ones. ``encode(code) -> bytes``, ``decode(data) -> (n,) bool``, ``bits(code)``."""

    name = "codec"
    ident = 0

    def __init__(self, n: int, k: int | None = None):
        self.n = check_int("n", n, 1)
        self.k = None if k is None else check_int("k", k, 0, self.n)

    # --- subclasses: payload of a code with `ones` ones -> (flags, extra header, body) ---------
    def _payload(self, code: np.ndarray, ones: int) -> tuple[int, bytes, bytes]:
        raise NotImplementedError

    def _decode_payload(self, body: bytes, flags: int, ones: int, extra: list[int]) -> np.ndarray:
        raise NotImplementedError

    _extra_fields = 0  # varints after k in the header

    def _check(self, code) -> tuple[np.ndarray, int]:
        arr = to_numpy(code, "code")
        if arr.ndim != 1 or arr.shape[0] != self.n:
            raise fail("code.shape", tuple(arr.shape), f"({self.n},), the codec's n")
        if arr.dtype != np.bool_:
            raise fail("code.dtype", str(arr.dtype), "bool (a binary hash)")
        ones = int(np.count_nonzero(arr))
        if self.k is not None and ones != self.k:
            raise fail("code.sum()", ones, f"{self.k}, the codec's k (number of active bits)")
        return np.ascontiguousarray(arr), ones

    def _crc(self, header_and_body: bytes, code: np.ndarray) -> bytes:
        crc = zlib.crc32(np.packbits(code).tobytes(), zlib.crc32(header_and_body))
        return crc.to_bytes(CHECKSUM_BYTES, "little")

    def encode(self, code) -> bytes:
        """The byte string of one (n,) bool code."""
        arr, ones = self._check(code)
        flags, extra, body = self._payload(arr, ones)
        header = bytes([self.ident << 4 | flags]) + _varint(self.n) + _varint(ones) + extra
        return header + body + self._crc(header + body, arr)

    def decode(self, data) -> np.ndarray:
        """The (n,) bool code of ``data``; ValueError naming what is wrong if it does not fit."""
        if not isinstance(data, (bytes, bytearray, memoryview)):
            raise fail("type(data)", type(data).__name__, "bytes")
        data = bytes(data)
        end = len(data) - CHECKSUM_BYTES
        if end < 3:
            raise fail("len(data)", len(data), f">= {3 + CHECKSUM_BYTES} (a header and a "
                       "checksum); the data is truncated")
        ident, flags = data[0] >> 4, data[0] & 0x0F
        if ident != self.ident:
            other = next((c.name for c in CODECS.values() if c.ident == ident), "no codec")
            raise fail("data[0]", data[0], f"a {self.name} header, not one of {other}")
        n, pos = _read_varint(data, 1, end)
        if n != self.n:
            raise fail("n (in data)", n, f"{self.n}, the codec's n (code width)")
        ones, pos = _read_varint(data, pos, end)
        if ones > n or (self.k is not None and ones != self.k):
            want = f"{self.k}, the codec's k" if self.k is not None else f"<= n={n}"
            raise fail("k (in data)", ones, want)
        extra = []
        for _ in range(self._extra_fields):
            value, pos = _read_varint(data, pos, end)
            extra.append(value)
        body = data[pos:end]
        if flags & PACKED:
            if len(body) != (n + 7) // 8:
                raise fail("len(payload)", len(body), f"{(n + 7) // 8} packed bytes (truncated)")
            code = np.unpackbits(np.frombuffer(body, np.uint8), count=n).astype(bool)
        else:
            code = self._decode_payload(body, flags, ones, extra)
        if self._crc(data[:end], code) != data[end:]:
            raise invalid("data", f"{len(data)} bytes", "must match its checksum (the data is "
                          "corrupted or truncated)", as_typed=True)
        return code

    def bits(self, code) -> int:
        """Measured size of one code: 8·len(encode(code))."""
        return 8 * len(self.encode(code))

    def encode_many(self, codes: np.ndarray) -> list[bytes]:
        return [self.encode(c) for c in np.asarray(codes)]

    def decode_many(self, blobs) -> np.ndarray:
        """(M, n) bool codes of M byte strings."""
        return np.stack([self.decode(b) for b in blobs]) if len(blobs) else np.zeros((0, self.n),
                                                                                      bool)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(n={self.n}, k={self.k})"


def _packed(code: np.ndarray) -> tuple[int, bytes, bytes]:
    return PACKED, b"", np.packbits(code).tobytes()


class IndexListCodec(Codec):
    """Active indices as little-endian uint16 (uint32 when n > 65,536): 16·k (32·k) bits."""

    name, ident = "index_list", 1

    @property
    def dtype(self) -> np.dtype:
        return np.dtype("<u2") if self.n <= 1 << 16 else np.dtype("<u4")

    def _payload(self, code, ones):
        return 0, b"", np.flatnonzero(code).astype(self.dtype).tobytes()

    def _decode_payload(self, body, flags, ones, extra):
        if len(body) != ones * self.dtype.itemsize:
            raise fail("len(payload)", len(body), f"{ones * self.dtype.itemsize} bytes "
                       f"({ones} indices); the data is truncated or corrupted")
        idx = np.frombuffer(body, self.dtype).astype(np.int64)
        if len(idx) and (idx[-1] >= self.n or (np.diff(idx) <= 0).any()):
            raise invalid("data", f"{len(body)} payload bytes", "must list increasing indices "
                          f"< n={self.n} (corrupted)", as_typed=True)
        code = np.zeros(self.n, dtype=bool)
        code[idx] = True
        return code


class ExactKCodec(Codec):
    """Range coding of a code given its k: log2 C(n, k) bits plus under 2 bytes of payload.

    Falls back to packed bits (flag PACKED) when log2 C(n, k) + 16 ≥ 8·⌈n/8⌉, i.e. for dense
    codes (κ near 1/2) where coding cannot save more than its own worst loss."""

    name, ident = "exact_k", 2

    def __init__(self, n: int, k: int | None = None):
        super().__init__(n, k)
        self._recip = ec.reciprocals(self.n)

    def _payload(self, code, ones):
        if log2_binomial(self.n, ones) + 16 >= 8 * ((self.n + 7) // 8):
            return _packed(code)
        return 0, b"", ec.encode_exact_k(code, ones, self._recip)

    def _decode_payload(self, body, flags, ones, extra):
        code, used = ec.decode_exact_k(body, self.n, ones, self._recip)
        if used < len(body):
            raise fail("len(payload)", len(body), f"<= {used} bytes, what the decoder read")
        return code


class GolombCodec(Codec):
    """Golomb-coded gaps (parameter m in the header, chosen per code); codes denser than 1/2
    are coded by their zeros (flag INVERTED); packed bits (flag PACKED) when that is no longer."""

    name, ident = "golomb", 3
    _extra_fields = 1

    def _payload(self, code, ones):
        inverted = ones > self.n // 2
        pos = np.flatnonzero(~code if inverted else code)
        gaps = np.diff(pos, prepend=-1) - 1
        m = ec.best_m(gaps, self.n)
        if ec.golomb_bits(gaps, m) + 8 * len(_varint(m)) >= 8 * ((self.n + 7) // 8):
            return PACKED, _varint(0), np.packbits(code).tobytes()
        stream = ec.golomb_encode(gaps, m)
        return (INVERTED if inverted else 0), _varint(m), np.packbits(stream).tobytes()

    def _decode_payload(self, body, flags, ones, extra):
        m = extra[0]
        if m < 1:
            raise fail("m (in data)", m, ">= 1 (the Golomb parameter)")
        count = self.n - ones if flags & INVERTED else ones
        stream = np.unpackbits(np.frombuffer(body, np.uint8)).astype(bool)
        gaps, used = ec.golomb_decode(stream, count, m)
        pos = np.cumsum(gaps + 1) - 1
        if (len(pos) and pos[-1] >= self.n) or (len(stream) - used) >= 8:
            raise invalid("data", f"{len(body)} payload bytes", f"must hold gaps that fit "
                          f"n={self.n} bits (corrupted)", as_typed=True)
        code = np.zeros(self.n, dtype=bool)
        code[pos] = True
        return ~code if flags & INVERTED else code


CODECS: dict[str, type[Codec]] = {c.name: c for c in (IndexListCodec, ExactKCodec, GolombCodec)}
CODEC_NAMES = ("none", *CODECS)


def check_codec_name(name) -> str:
    """``name`` if it is one of :data:`CODEC_NAMES`, else the one-line ValueError."""
    if name not in CODEC_NAMES:
        raise fail("codec", name, "one of " + ", ".join(CODEC_NAMES))
    return name


def make_codec(name: str, n: int, k: int | None = None) -> Codec:
    """The codec called ``name`` (not "none") for codes of width n (and, optionally, k ones)."""
    if check_codec_name(name) == "none":
        raise fail("codec", name, "one of " + ", ".join(CODECS) + " (none stores no bytes)")
    return CODECS[name](n, k)


def log2_binomial(n: int, k: int) -> float:
    """log2 C(n, k) via lgamma (the exact-k bound, ≤ n·H(k/n))."""
    return (math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)) / math.log(2)
