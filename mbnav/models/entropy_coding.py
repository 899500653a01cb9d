"""Bit-stream kernels of the hash codecs (:mod:`mbnav.models.codecs`): a range coder for codes
with exactly k ones, and Golomb coding of the gaps between ones.

Exact-k range coder. Bit i of a code with a ones among the b = n − i bits left is coded with

    P(y_i = 1) = a / b                                    (sampling k of n without replacement)

so a code costs −log2 Π P = log2 C(n, k) bits plus the coder's loss. Bits after the last one (or
when every bit left is a one) are implied and not coded. The coder keeps a 32-bit interval
[low, low + range) and emits a byte whenever range < 2^24; P is applied as the integer
p24 = (a·⌊2^40/b⌋) >> 16 ≈ a·2^24/b and split = (range·p24) >> 24 (clamped to [1, range − 1]),
integer arithmetic only, so the encoder and decoder agree bit for bit on every machine. It ends
with the one byte (at most) that puts a zero-padded value inside the last interval, and drops
trailing zero bytes (the decoder reads zeros past the end). Measured loss: under 2 bytes per
code. The loops are compiled by numba when it is installed, else they run as plain Python
(same bytes, about 100× slower).

Golomb gaps. With g_j = p_j − p_{j−1} − 1 the zeros before the j-th one (p_0 = −1), each gap is
q = g // m in unary (q zeros, then a one) and r = g % m in truncated binary: with
b = ⌈log2 m⌉ and u = 2^b − m, r < u takes b − 1 bits, else r + u takes b bits. The streams are
laid out as [all unary parts][the first b − 1 bits of every r][the b-th bits, where needed], so
both directions are vectorised numpy (no per-gap Python loop).
"""

from __future__ import annotations

import numpy as np

from mbnav.config import invalid

try:
    from numba import njit
except ImportError:  # pragma: no cover - exercised where numba is absent
    def njit(*args, **kwargs):
        return args[0] if args and callable(args[0]) else (lambda f: f)

TOP = 1 << 24
FULL = 1 << 32


def reciprocals(n: int) -> np.ndarray:
    """(n + 1,) int64 table ⌊2^40 / b⌋ for b = 1..n (entry 0 unused)."""
    return (np.int64(1) << 40) // np.maximum(np.arange(n + 1, dtype=np.int64), 1)


@njit(cache=True)
def _carry(out, pos):  # pragma: no cover - compiled
    j = pos - 1
    while out[j] == 255:
        out[j] = 0
        j -= 1
    out[j] += 1


@njit(cache=True)
def _encode_exact_k(bits, k, recip):  # pragma: no cover - compiled
    n = bits.shape[0]
    out = np.zeros(n // 8 + 16, np.uint8)
    pos, low, rng, a = 0, 0, FULL - 1, k
    for i in range(n):
        b = n - i
        if a == 0 or a == b:
            break
        split = (rng * ((a * recip[b]) >> 16)) >> 24
        split = min(max(split, 1), rng - 1)
        bit = 1 if bits[i] else 0
        a -= bit
        low += split * (1 - bit)
        rng = split + (1 - bit) * (rng - 2 * split)
        if low >= FULL:
            low -= FULL
            _carry(out, pos)
        while rng < TOP:
            out[pos] = (low >> 24) & 255
            pos += 1
            low = (low << 8) & (FULL - 1)
            rng <<= 8
    nb, v = 0, 0
    for nb in range(5):  # fewest bytes whose zero-padded value lies in [low, low + range)
        g = 1 << (32 - 8 * nb)
        v = (low + g - 1) // g * g
        if v < low + rng:
            break
    if v >= FULL:
        v -= FULL
        _carry(out, pos)
    for t in range(nb):
        out[pos] = (v >> (24 - 8 * t)) & 255
        pos += 1
    while pos > 0 and out[pos - 1] == 0:
        pos -= 1
    return out[:pos].copy()


@njit(cache=True)
def _decode_exact_k(data, n, k, recip):  # pragma: no cover - compiled
    bits = np.zeros(n, np.bool_)
    m = data.shape[0]
    val, p = 0, 0
    for _ in range(4):
        val = (val << 8) | (int(data[p]) if p < m else 0)
        p += 1
    rng, a = FULL - 1, k
    for i in range(n):
        b = n - i
        if a == 0:
            break
        if a == b:
            bits[i:] = True
            break
        split = (rng * ((a * recip[b]) >> 16)) >> 24
        split = min(max(split, 1), rng - 1)
        bit = 1 if val < split else 0
        bits[i] = bit == 1
        a -= bit
        val -= split * (1 - bit)
        rng = split + (1 - bit) * (rng - 2 * split)
        while rng < TOP:
            val = (val << 8) | (int(data[p]) if p < m else 0)
            p += 1
            rng <<= 8
    return bits, p


def encode_exact_k(code: np.ndarray, k: int, recip: np.ndarray) -> bytes:
    """Range-code a (n,) bool code with exactly k ones (the caller checks k); payload bytes."""
    return _encode_exact_k(np.ascontiguousarray(code, dtype=np.bool_), int(k), recip).tobytes()


def decode_exact_k(payload: bytes, n: int, k: int, recip: np.ndarray) -> tuple[np.ndarray, int]:
    """Inverse of :func:`encode_exact_k`: ((n,) bool code, bytes the decoder read)."""
    data = np.frombuffer(payload, dtype=np.uint8)
    return _decode_exact_k(data, int(n), int(k), recip)


# --- Golomb coding of gaps --------------------------------------------------------------------
def _split(m: int) -> tuple[int, int]:
    b = int(m - 1).bit_length()  # ⌈log2 m⌉
    return b, (1 << b) - m


def golomb_bits(gaps: np.ndarray, m: int) -> int:
    """Length in bits of the Golomb code of ``gaps`` with parameter m."""
    b, u = _split(m)
    q, r = np.divmod(gaps, m)
    return int(q.sum()) + len(gaps) * (b + 1) - int(np.count_nonzero(r < u)) * (b > 0)


def best_m(gaps: np.ndarray, n: int) -> int:
    """The Golomb parameter: the shortest of m0 − 1, m0, m0 + 1 (measured: a second pass),
    m0 = ⌈log(2 − p) / −log(1 − p)⌉ the optimum for geometric gaps of density p (Gallager and
    van Voorhis 1975)."""
    if len(gaps) == 0:
        return 1
    p = len(gaps) / n
    m0 = 1 if p >= 0.5 else int(np.ceil(np.log(2 - p) / -np.log1p(-p)))
    return min(sorted({max(1, m0 - 1), m0, m0 + 1}), key=lambda m: golomb_bits(gaps, m))


def golomb_encode(gaps: np.ndarray, m: int) -> np.ndarray:
    """(len,) bool bit stream of the gaps (int64 ≥ 0) with parameter m."""
    b, u = _split(m)
    q, r = np.divmod(gaps, m)
    ends = np.cumsum(q + 1) - 1                      # the one closing each unary part
    unary = np.zeros(int(ends[-1]) + 1 if len(gaps) else 0, dtype=bool)
    unary[ends] = True
    if b == 0:
        return unary
    long_ = r >= u
    t = np.where(long_, (r + u) >> 1, r)             # first b − 1 bits
    shifts = np.arange(b - 2, -1, -1)
    head = ((t[:, None] >> shifts) & 1).astype(bool).ravel()
    tail = ((r[long_] + u) & 1).astype(bool)
    return np.concatenate([unary, head, tail])


def _truncated(stream: np.ndarray, count: int) -> ValueError:
    return invalid("data", f"{len(stream)} bits", f"must hold the whole Golomb stream of {count} "
                   "gaps (truncated)", as_typed=True)


def golomb_decode(stream: np.ndarray, count: int, m: int) -> tuple[np.ndarray, int]:
    """Inverse of :func:`golomb_encode`: (count gaps, bits used). ValueError if too short."""
    b, u = _split(m)
    ones = np.flatnonzero(stream)[:count]
    if len(ones) < count:
        raise _truncated(stream, count)
    q = np.diff(ones, prepend=-1) - 1
    used = int(ones[-1]) + 1 if count else 0
    if b == 0:
        return q, used
    head = stream[used:used + count * (b - 1)]
    if len(head) < count * (b - 1):
        raise _truncated(stream, count)
    weights = 1 << np.arange(b - 2, -1, -1, dtype=np.int64)
    t = head.reshape(count, b - 1).astype(np.int64) @ weights
    used += count * (b - 1)
    long_ = t >= u
    tail = stream[used:used + int(long_.sum())]
    if len(tail) < long_.sum():
        raise _truncated(stream, count)
    r = t.copy()
    r[long_] = 2 * t[long_] + tail.astype(np.int64) - u
    return q * m + r, used + len(tail)
