"""Theory of the mushroom-body models: capacity, entropy, model sizes, operation counts.

Pure functions of plain numbers (no torch). Notation: N_PN input pixels, N_KC Kenyon cells,
κ = k/N_KC the fraction of active KCs, m the number of learned views, p_err the probability that a
novel view is mistaken for a familiar one (MBON novelty 0).

The paper's checks (arXiv 2303.08109, §4.1 and Tables 1–2):
    >>> round(required_kcs(25, 0.05, 0.01))
    330
    >>> round(entropy(0.1), 4), round(entropy(0.05), 4)
    (0.469, 0.2864)
    >>> csr_item_bits(32000, 0.05) / 32000
    0.8
"""

from __future__ import annotations

import math

from mbnav.config import check_int, check_real, fail

# Kept free of torch (and of mbnav.models) so that analysis code can import it cheaply.

ENCODERS = ("flyhash", "lsh", "perfect")
READOUTS = ("memory", "mbon")


def _kappa(kappa) -> float:
    return check_real("kappa", kappa, 0.0, 1.0)


def _p(name, p) -> float:
    return check_real(name, p, 0.0, 1.0)


def p_err(m: float, n_kc: int, kappa: float) -> float:
    """P(a random view is taken as familiar) after learning m random views (Ardin et al. 2016):

        p_err = (1 − κ(1 − κ)^m)^N_KC

    Each KC independently is active in the probe and silent in all m learned views with
    probability κ(1 − κ)^m; the probe looks familiar when no KC is.
    """
    m = check_real("m", m, 0.0, math.inf, low_open=False)
    n_kc = check_int("n_kc", n_kc, 1)
    kappa = _kappa(kappa)
    return math.exp(n_kc * math.log1p(-kappa * (1.0 - kappa) ** m))


def capacity(n_kc: int, kappa: float, p_error: float) -> float:
    """Views an MBON can learn before p_err reaches ``p_error`` (the paper's §4.1):

        m = [log(1 − p_err^{1/N_KC}) − log κ] / log(1 − κ)
    """
    n_kc = check_int("n_kc", n_kc, 1)
    kappa, p_error = _kappa(kappa), _p("p_error", p_error)
    return (math.log(-math.expm1(math.log(p_error) / n_kc)) - math.log(kappa)) / math.log1p(-kappa)


def required_kcs(m: float, kappa: float, p_error: float) -> float:
    """KCs needed for p_err = ``p_error`` after m views (the inverse of :func:`p_err` in N_KC):

        N_KC = log p_err / log(1 − κ(1 − κ)^m)
    """
    m = check_real("m", m, 0.0, math.inf, low_open=False)
    kappa, p_error = _kappa(kappa), _p("p_error", p_error)
    return math.log(p_error) / math.log1p(-kappa * (1.0 - kappa) ** m)


def p_err_fixed_k(m: int, n_kc: int, k: int) -> float:
    """p_err for codes with exactly k of N_KC bits set, each a uniform random k-subset.

    D_t = number of silenced KCs after t views is a Markov chain: a view adds j new KCs with the
    hypergeometric probability C(N − d, j)·C(d, k − j)/C(N, k). Then

        p_err = E[C(D_m, k)] / C(N, k)

    This is the exact value for ideal k-WTA codes; :func:`p_err` is its Bernoulli(κ = k/N)
    approximation (it over-estimates p_err, because a Bernoulli probe may have fewer ones).
    """
    m = check_int("m", m, 0)
    n_kc = check_int("n_kc", n_kc, 1)
    k = check_int("k", k, 1, n_kc)
    total = math.comb(n_kc, k)
    dist = [0.0] * (n_kc + 1)
    dist[0] = 1.0
    for _ in range(m):
        new = [0.0] * (n_kc + 1)
        for d, pd in enumerate(dist):
            if pd == 0.0:
                continue
            for j in range(max(0, k - d), min(k, n_kc - d) + 1):
                new[d + j] += pd * math.comb(n_kc - d, j) * math.comb(d, k - j) / total
        dist = new
    return sum(pd * math.comb(d, k) for d, pd in enumerate(dist) if pd) / total


def mbon_mean_novelty(m: float, n_kc: int, kappa: float) -> float:
    """Expected MBON novelty (η = 1) of a random view after m random views: N_KC·κ·(1 − κ)^m."""
    m = check_real("m", m, 0.0, math.inf, low_open=False)
    return check_int("n_kc", n_kc, 1) * _kappa(kappa) * (1.0 - kappa) ** m


def entropy(kappa: float) -> float:
    """Bit entropy of a Bernoulli(κ) bit, H(κ) = −κ log₂ κ − (1 − κ) log₂(1 − κ), in bits."""
    kappa = check_real("kappa", kappa, 0.0, 1.0, low_open=False, high_open=False)
    if kappa in (0.0, 1.0):
        return 0.0
    return -kappa * math.log2(kappa) - (1.0 - kappa) * math.log2(1.0 - kappa)


def entropy_bound_bits(n_kc: int, kappa: float) -> float:
    """Shannon bound for a losslessly compressed hash of i.i.d. Bernoulli(κ) bits: N_KC·H(κ)."""
    return check_int("n_kc", n_kc, 1) * entropy(_kappa(kappa))


def binomial_entropy(n: int, p: float) -> float:
    """Entropy in bits of Binomial(n, p): −Σ_c P(c) log₂ P(c)."""
    n = check_int("n", n, 0)
    p = check_real("p", p, 0.0, 1.0, low_open=False, high_open=False)
    probs = [math.comb(n, c) * p**c * (1 - p) ** (n - c) for c in range(n + 1)]
    return -sum(q * math.log2(q) for q in probs if q > 0)


def mbon_entropy_bits(n_kc: int, kappa: float, m: int, learning_rate: float = 1.0) -> float:
    """Entropy bound of an MBON's weights after m views of i.i.d. Bernoulli(κ) bits.

    w_j = (1 − η)^{c_j}, c_j ~ Binomial(m, κ). At η = 1 the weight is a bit, 0 with probability
    1 − (1 − κ)^m: N_KC·H(1 − (1 − κ)^m). For η < 1 it is N_KC·H(Binomial(m, κ)).
    """
    n_kc, kappa, m = check_int("n_kc", n_kc, 1), _kappa(kappa), check_int("m", m, 0)
    rate = check_real("learning_rate", learning_rate, 0.0, 1.0, high_open=False)
    if rate == 1.0:
        return n_kc * entropy(1.0 - (1.0 - kappa) ** m)
    return n_kc * binomial_entropy(m, kappa)


# --- model sizes (the paper's Table 1) -------------------------------------------------------

def weight_bits(encoder: str, n_pn: int, n_kc: int) -> int:
    """Bits of W as the paper counts them (Table 1): FlyHash N_PN·N_KC (one bit per entry),
    LSH 64·N_PN·N_KC (a 64-bit real per entry), perfect memory 0."""
    encoder = _encoder(encoder)
    n_pn, n_kc = check_int("n_pn", n_pn, 1), check_int("n_kc", n_kc, 1)
    return {"flyhash": n_pn * n_kc, "lsh": 64 * n_pn * n_kc, "perfect": 0}[encoder]


def csr_weight_bits(n_kc: int, fan_in: float = 10.0, index_bits: int = 16,
                    offset_bits: int = 32) -> float:
    """Expected bits of FlyHash's W in CSR form: fan_in·N_KC column indices of ``index_bits``
    (uint16 suffices for N_PN ≤ 65,536) plus N_KC + 1 row offsets of ``offset_bits``."""
    n_kc = check_int("n_kc", n_kc, 1)
    fan_in = check_real("fan_in", fan_in, 0.0, math.inf)
    return fan_in * n_kc * index_bits + (n_kc + 1) * offset_bits


def item_bits(encoder: str, n_pn: int, n_kc: int) -> int:
    """Bits of one stored item (Table 1): N_KC for the binary hashes, 8·N_PN for uint8 pixels."""
    encoder = _encoder(encoder)
    n_pn, n_kc = check_int("n_pn", n_pn, 1), check_int("n_kc", n_kc, 1)
    return 8 * n_pn if encoder == "perfect" else n_kc


def csr_item_bits(n_kc: int, kappa: float, index_bits: int = 16) -> int:
    """Bits of one k-WTA hash stored as its list of active indices: index_bits·round(κ·N_KC).
    The paper: 0.8·N_KC at N_KC = 32,000, κ = 0.05 with uint16."""
    n_kc = check_int("n_kc", n_kc, 1)
    return check_int("index_bits", index_bits, 1) * round(_kappa(kappa) * n_kc)


def mbon_bits(n_kc: int, learning_rate: float = 1.0) -> int:
    """Bits of an MBON's weights: N_KC at η = 1 (binary), 32·N_KC (float32) otherwise."""
    n_kc = check_int("n_kc", n_kc, 1)
    rate = check_real("learning_rate", learning_rate, 0.0, 1.0, high_open=False)
    return n_kc * (1 if rate == 1.0 else 32)


def model_size_bits(encoder: str, readout: str, n_pn: int, n_kc: int, n_items: int,
                    kappa: float | None = None, learning_rate: float = 1.0,
                    fan_in: float = 10.0) -> dict:
    """Sizes of a whole model in bits: {"weights", "weights_csr", "memory", "memory_csr",
    "entropy_bound"}.

    weights: W per Table 1; weights_csr: FlyHash's W as uint16 CSR (else = weights). memory: the
    stored items (n_items·item_bits) or the MBON's weights. memory_csr: FlyHash hashes as uint16
    index lists (else = memory). entropy_bound: n_items·N_KC·H(κ) for stored hashes (κ = 0.5 for
    LSH), the raw size for pixels, :func:`mbon_entropy_bits` for an MBON.
    """
    encoder, readout = _encoder(encoder), _readout(readout)
    n_items = check_int("n_items", n_items, 0)
    if encoder == "lsh":
        kappa = 0.5
    elif encoder == "flyhash":
        kappa = _kappa(kappa)
    elif readout == "mbon":
        raise fail("readout", readout, "'memory' for encoder='perfect' (MBONs need binary codes)")
    weights = weight_bits(encoder, n_pn, n_kc)
    weights_csr = csr_weight_bits(n_kc, fan_in) if encoder == "flyhash" else weights
    if readout == "mbon":
        memory = memory_csr = mbon_bits(n_kc, learning_rate)
        bound = mbon_entropy_bits(n_kc, kappa, n_items, learning_rate)
    else:
        memory = n_items * item_bits(encoder, n_pn, n_kc)
        memory_csr = n_items * csr_item_bits(n_kc, kappa) if encoder == "flyhash" else memory
        bound = memory if encoder == "perfect" else n_items * entropy_bound_bits(n_kc, kappa)
    return {"weights": weights, "weights_csr": weights_csr, "memory": memory,
            "memory_csr": memory_csr, "entropy_bound": bound}


# --- run-time operations (the paper's Table 2) -----------------------------------------------

def operation_counts(encoder: str, n_pn: int, n_kc: int, kappa: float | None = None,
                     fan_in: float = 10.0) -> dict:
    """Operations to encode one input and to compare it with one stored item (Table 2).

    encoding: FlyHash needs no multiplication, (fan_in − 1)·N_KC additions (9·N_KC at fan-in 10)
    and one k-WTA; LSH N_PN·N_KC multiplications and (N_PN − 1)·N_KC additions; perfect memory
    nothing. evaluating (per stored item): the hashes need N_KC XORs and at most 2κ·N_KC (FlyHash)
    or N_KC (LSH) additions to count the differing bits; Euclidean distance on pixels needs
    N_PN + 1 multiplications (N_PN squares, as the paper counts them) and 2·N_PN − 1
    additions/subtractions. Values are the paper's upper bounds, as floats.
    """
    encoder = _encoder(encoder)
    n_pn, n_kc = check_int("n_pn", n_pn, 1), check_int("n_kc", n_kc, 1)
    if encoder == "flyhash":
        kappa = _kappa(kappa)
        enc = {"multiplication": 0.0, "addition": (fan_in - 1.0) * n_kc, "kwta": 1.0}
        ev = {"xor": float(n_kc), "multiplication": 0.0, "addition": 2.0 * kappa * n_kc}
    elif encoder == "lsh":
        enc = {"multiplication": float(n_pn * n_kc), "addition": float((n_pn - 1) * n_kc),
               "kwta": 0.0}
        ev = {"xor": float(n_kc), "multiplication": 0.0, "addition": float(n_kc)}
    else:
        enc = {"multiplication": 0.0, "addition": 0.0, "kwta": 0.0}
        ev = {"xor": 0.0, "multiplication": float(n_pn + 1), "addition": float(2 * n_pn - 1)}
    return {"encoding": enc, "evaluating": ev}


def _encoder(name) -> str:
    if name not in ENCODERS:
        raise fail("encoder", name, "one of flyhash, lsh, perfect")
    return name


def _readout(name) -> str:
    if name not in READOUTS:
        raise fail("readout", name, "one of memory, mbon")
    return name
