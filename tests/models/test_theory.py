"""mbnav.theory against the paper's numbers, its own inverses, and brute force."""

import itertools
import math

import pytest

from mbnav import theory


def test_paper_values_to_four_digits():
    assert round(theory.required_kcs(25, 0.05, 0.01)) == 330
    assert theory.required_kcs(25, 0.05, 0.01) == pytest.approx(329.7, abs=0.05)
    assert round(theory.entropy(0.1), 4) == 0.4690
    assert round(theory.entropy(0.05), 4) == 0.2864
    assert theory.entropy_bound_bits(32000, 0.05) == pytest.approx(0.2864 * 32000, rel=1e-4)
    assert theory.csr_item_bits(32000, 0.05) == 0.8 * 32000
    assert round(theory.p_err(25, 330, 0.05), 4) == 0.0100
    assert round(theory.capacity(330, 0.05, 0.01), 4) == 25.0159
    assert theory.entropy(0.5) == 1.0 and theory.entropy(0.0) == 0.0


@pytest.mark.parametrize("n_kc,kappa,p", [(330, 0.05, 0.01), (32000, 0.1, 1e-3), (1000, 0.5, 0.2)])
def test_inverses_agree(n_kc, kappa, p):
    m = theory.capacity(n_kc, kappa, p)
    assert theory.p_err(m, n_kc, kappa) == pytest.approx(p, rel=1e-9)
    assert theory.required_kcs(m, kappa, p) == pytest.approx(n_kc, rel=1e-9)


def test_capacity_grows_as_kappa_shrinks():
    caps = [theory.capacity(32000, k, 0.01) for k in (0.5, 0.1, 0.05, 0.01)]
    assert caps == sorted(caps)


def brute_force_fixed_k(m, n, k):
    """Exact p_err by enumerating every sequence of m learned k-subsets and every probe."""
    subsets = [frozenset(c) for c in itertools.combinations(range(n), k)]
    hits = total = 0
    for learned in itertools.product(subsets, repeat=m):
        seen = frozenset().union(*learned)
        hits += sum(probe <= seen for probe in subsets)
        total += len(subsets)
    return hits / total


@pytest.mark.parametrize("m,n,k", [(1, 5, 2), (2, 6, 2), (3, 5, 1), (2, 5, 3), (0, 4, 2)])
def test_fixed_k_formula_by_enumeration(m, n, k):
    assert theory.p_err_fixed_k(m, n, k) == pytest.approx(brute_force_fixed_k(m, n, k), abs=1e-12)


def test_fixed_k_below_bernoulli():
    assert theory.p_err_fixed_k(25, 330, 16) < theory.p_err(25, 330, 16 / 330)


def test_mean_novelty_and_mbon_entropy():
    assert theory.mbon_mean_novelty(25, 330, 0.05) == pytest.approx(330 * 0.05 * 0.95**25)
    assert theory.mbon_entropy_bits(100, 0.5, 1) == pytest.approx(100.0)
    assert theory.mbon_entropy_bits(10, 0.5, 2, 0.5) == pytest.approx(10 * 1.5)  # Bin(2, ½)
    assert theory.mbon_entropy_bits(10, 0.2, 0) == 0.0


def test_model_sizes_table_1():
    n_pn, n_kc = 726, 32000
    assert theory.weight_bits("flyhash", n_pn, n_kc) == n_pn * n_kc
    assert theory.weight_bits("lsh", n_pn, n_kc) == 64 * n_pn * n_kc
    assert theory.weight_bits("perfect", n_pn, n_kc) == 0
    assert theory.item_bits("perfect", n_pn, n_kc) == 5808  # the paper's 726 8-bit pixels
    assert theory.item_bits("lsh", n_pn, n_kc) == n_kc
    assert theory.csr_weight_bits(n_kc, 10) == 16 * 10 * n_kc + 32 * (n_kc + 1)
    assert theory.mbon_bits(n_kc) == n_kc and theory.mbon_bits(n_kc, 0.5) == 32 * n_kc
    fh = theory.model_size_bits("flyhash", "memory", n_pn, n_kc, 25, kappa=0.05)
    assert fh["memory"] == 25 * n_kc and fh["memory_csr"] == 25 * 0.8 * n_kc
    assert fh["entropy_bound"] == pytest.approx(25 * n_kc * theory.entropy(0.05))
    lsh = theory.model_size_bits("lsh", "memory", n_pn, n_kc, 25)
    assert lsh["entropy_bound"] == lsh["memory"] == 25 * n_kc
    mbon = theory.model_size_bits("flyhash", "mbon", n_pn, n_kc, 25, kappa=0.05)
    assert mbon["memory"] == n_kc
    assert mbon["entropy_bound"] == pytest.approx(n_kc * theory.entropy(1 - 0.95**25))


def test_operation_counts_table_2():
    n_pn, n_kc = 726, 32000
    fh = theory.operation_counts("flyhash", n_pn, n_kc, kappa=0.05)
    assert fh["encoding"] == {"multiplication": 0, "addition": 9 * n_kc, "kwta": 1}
    assert fh["evaluating"] == {"xor": n_kc, "multiplication": 0, "addition": 0.1 * n_kc}
    lsh = theory.operation_counts("lsh", n_pn, n_kc)
    assert lsh["encoding"]["multiplication"] == n_pn * n_kc
    assert lsh["encoding"]["addition"] == (n_pn - 1) * n_kc
    assert lsh["evaluating"]["addition"] == n_kc
    pm = theory.operation_counts("perfect", n_pn, n_kc)
    assert pm["evaluating"] == {"xor": 0, "multiplication": n_pn + 1, "addition": 2 * n_pn - 1}


@pytest.mark.parametrize("call,param", [
    (lambda: theory.p_err(25, 0, 0.05), "n_kc"),
    (lambda: theory.p_err(-1, 330, 0.05), "m"),
    (lambda: theory.p_err(25, 330, 1.0), "kappa"),
    (lambda: theory.capacity(330, 0.0, 0.01), "kappa"),
    (lambda: theory.capacity(330, 0.05, 1.0), "p_error"),
    (lambda: theory.required_kcs(25, 0.05, 0.0), "p_error"),
    (lambda: theory.required_kcs(25, float("nan"), 0.1), "kappa"),
    (lambda: theory.entropy(1.5), "kappa"),
    (lambda: theory.p_err_fixed_k(2, 10, 11), "k"),
    (lambda: theory.weight_bits("flyhsh", 726, 10), "encoder"),
    (lambda: theory.model_size_bits("perfect", "mbon", 726, 726, 3), "readout"),
    (lambda: theory.model_size_bits("lsh", "stored", 726, 10, 3), "readout"),
    (lambda: theory.mbon_bits(10, 0.0), "learning_rate"),
])
def test_bad_input(call, param):
    with pytest.raises(ValueError, match=rf"^{param}=.* is invalid: must be "):
        call()


def test_entropy_symmetric():
    for k in (0.01, 0.2, 0.37):
        assert theory.entropy(k) == pytest.approx(theory.entropy(1 - k))
        assert theory.entropy(k) == pytest.approx(theory.binomial_entropy(1, k))
    assert math.isclose(theory.binomial_entropy(2, 0.5), 1.5)
