"""InfoMax (Baddeley et al. 2012): the rule against numpy by hand, familiarity on trained and
rotated views (real renders of the paper route), stability, keys, and a run end to end."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest
import torch

from mbnav.experiment import build_model, compose, run
from mbnav.models import InfoMax, MushroomBody, PerfectMemory
from mbnav.models.protocols import Readout, check_readout

torch.set_num_threads(1)


def by_hand(w, views, eta):
    """The rule in numpy, one view after another: x standardised, h = W x, y = tanh h,
    W += (eta / N) (W - (y + h) h^T W)."""
    w = np.array(w, np.float64)
    for x in np.asarray(views, np.float64):
        x = (x - x.mean()) / x.std()
        h = w @ x
        y = np.tanh(h)
        w = w + eta / len(x) * (w - np.outer(y + h, h) @ w)
    return w


def test_initial_weights_are_seeded_rows_of_mean_0_sd_1():
    a, b, c = InfoMax(50, seed=3), InfoMax(50, seed=3), InfoMax(50, seed=4)
    assert torch.equal(a.weights, b.weights) and not torch.equal(a.weights, c.weights)
    w = a.weights.double()
    assert w.shape == (50, 50)
    assert torch.allclose(w.mean(1), torch.zeros(50, dtype=torch.float64), atol=1e-6)
    assert torch.allclose(w.std(1, unbiased=False), torch.ones(50, dtype=torch.float64), atol=1e-5)
    gen = torch.Generator().manual_seed(3)          # a seeded Gaussian, each row standardised
    raw = torch.randn(50, 50, generator=gen, dtype=torch.float64)
    raw = (raw - raw.mean(1, keepdim=True)) / raw.std(1, unbiased=False, keepdim=True)
    assert torch.allclose(w, raw, atol=1e-6)
    assert InfoMax(20, seed=0, n_hidden=7).weights.shape == (7, 20)


def test_one_update_of_a_3_input_2_hidden_net_matches_numpy_by_hand():
    net = InfoMax(3, seed=0, n_hidden=2, learning_rate=0.5)
    w0 = net.weights.double().numpy().copy()
    x = np.array([1.0, 4.0, 7.0])
    net.learn(torch.tensor(x))
    # by hand: x -> (-1.2247, 0, 1.2247); h = W0 x; dW = (0.5 / 3) (W0 - (tanh h + h) h^T W0)
    xs = np.array([-1.0, 0.0, 1.0]) * np.sqrt(1.5)
    h = w0 @ xs
    expect = w0 + 0.5 / 3 * (w0 - np.outer(np.tanh(h) + h, h) @ w0)
    assert np.allclose(net.weights.numpy(), expect, atol=1e-6)
    assert not np.allclose(expect, w0)
    assert net.n_learned == 1
    d = net.novelty(torch.tensor(x))                 # novelty = sum |W x|
    assert d.shape == () and float(d) == pytest.approx(np.abs(expect @ xs).sum(), rel=1e-5)


def test_views_are_learned_in_order_and_passes_repeat_each_view():
    rng = np.random.default_rng(1)
    views = rng.normal(size=(4, 10))
    net = InfoMax(10, seed=2, n_hidden=6, learning_rate=0.05, passes=3)
    w0 = net.weights.double().numpy()
    net.learn(torch.tensor(views[:2]))
    net.learn(torch.tensor(views[2:]))               # two calls = one call of all four
    expect = by_hand(w0, np.repeat(views, 3, axis=0), 0.05)
    assert np.allclose(net.weights.numpy(), expect, atol=1e-5)
    assert net.n_learned == 4
    other = InfoMax(10, seed=2, n_hidden=6, learning_rate=0.05, passes=3)
    other.learn(torch.tensor(views[::-1].copy()))    # another order, another W
    assert not np.allclose(other.weights.numpy(), expect, atol=1e-3)


def test_novelty_falls_on_trained_views_and_reset_forgets(paper_views):
    train, _ = paper_views
    net = InfoMax(726, seed=0)
    rng = np.random.default_rng(0)
    unseen = rng.integers(0, 256, (25, 726), dtype=np.uint8)
    before = net.weights.clone()
    net.learn(torch.from_numpy(train))
    d_train = net.novelty(torch.from_numpy(train)).numpy()
    d_unseen = net.novelty(torch.from_numpy(unseen)).numpy()
    assert d_train.shape == (25,) and d_train.dtype == np.float32
    assert d_train.max() < d_unseen.min(), (d_train.max(), d_unseen.min())
    assert not torch.equal(net.weights, before)
    untrained = InfoMax(726, seed=0)                 # W's random start: no such gap
    untrained.learn(torch.from_numpy(unseen[:1]))
    d0 = untrained.novelty(torch.from_numpy(train)).numpy()
    assert d_train.mean() < 0.8 * d0.mean()          # learning lowered the trained views' novelty
    net.reset()
    assert torch.equal(net.weights, before) and net.n_learned == 0
    with pytest.raises(ValueError, match=r"^n_learned=0 is invalid: must be >= 1"):
        net.novelty(torch.from_numpy(train))


def test_rotated_views_are_least_novel_at_0_deg(paper_views):
    """The rotational familiarity function of real renders at 5 trained poses of the paper
    route (headings -90..90 deg around each): minimum at 0 deg, and a real dip."""
    train, ridf = paper_views
    net = InfoMax(726, seed=0)
    net.learn(torch.from_numpy(train))
    offsets = np.arange(-90, 91, 10)
    for views in ridf:                               # (19, 726) per pose
        d = net.novelty(torch.from_numpy(views)).numpy()
        assert offsets[d.argmin()] == 0, d.round(0)
        assert d[offsets == 0][0] < 0.8 * np.median(d)


def test_weights_stay_finite_over_1000_views(paper_views):
    train, _ = paper_views
    rng = np.random.default_rng(0)                   # the trained views, rolled (rotated) at random
    grids = train.reshape(25, 11, 66)
    views = np.stack([np.roll(grids[i % 25], rng.integers(66), axis=1).ravel()
                      for i in range(1000)])
    net = InfoMax(726, seed=0)
    net.learn(torch.from_numpy(views))
    assert torch.isfinite(net.weights).all() and net.weights.abs().max() < 100
    assert net.n_learned == 1000 and net.size_bits() == 32 * 726 * 726   # fixed size
    d = net.novelty(torch.from_numpy(views[:50])).numpy()
    assert np.isfinite(d).all()


def test_a_diverging_learning_rate_is_refused_in_one_line():
    net = InfoMax(726, seed=0, learning_rate=0.01)   # eta * n_hidden = 7.3
    rng = np.random.default_rng(0)
    views = rng.integers(0, 256, (50, 726), dtype=np.uint8)
    with pytest.raises(ValueError, match=r"^learning_rate=0.01 is invalid: must be small enough"
                                         r" that W stays finite \(it diverged at n_hidden=726, "
                                         r"n_kc=726; learning_rate <= ([0-9.e-]+) keeps W finite "
                                         r"on these 50 views from this start\)$") as err:
        net.learn(torch.from_numpy(views))
    assert net.n_learned == 0 and torch.isfinite(net.weights).all()
    assert torch.equal(net.weights, InfoMax(726, seed=0).weights)    # nothing kept
    hint = float(re.search(r"learning_rate <= ([0-9.e-]+) keeps", str(err.value))[1])
    assert hint < 0.01
    ok = InfoMax(726, seed=0, learning_rate=hint)    # the hinted rate works on the same views
    ok.learn(torch.from_numpy(views))
    assert ok.n_learned == 50 and torch.isfinite(ok.weights).all()


@pytest.mark.parametrize(("n_hidden", "rate"), [(1, 0.5), (4, 0.125)])
def test_the_hint_for_few_hidden_units_is_smaller_than_the_refused_rate(paper_views, n_hidden,
                                                                        rate):
    """At N_H = 1 and 4 some starts diverge on the paper route's views even at eta * N_H = 0.5;
    the error's rate is below the refused one (not 1 / N_H) and learning at it succeeds."""
    train, _ = paper_views
    diverged = 0
    for seed in range(40):
        net = InfoMax(726, seed=seed, n_hidden=n_hidden, learning_rate=rate)
        try:
            net.learn(torch.from_numpy(train))
        except ValueError as err:
            diverged += 1
            hint = float(re.search(r"learning_rate <= ([0-9.e-]+) keeps W finite", str(err))[1])
            assert hint < rate
            ok = InfoMax(726, seed=seed, n_hidden=n_hidden, learning_rate=hint)
            ok.learn(torch.from_numpy(train))
            assert torch.isfinite(ok.weights).all()
            assert net.stable_rate(torch.from_numpy(train)) >= hint   # W unchanged by the search
    assert diverged >= 1


def test_stable_rate_keeps_a_rate_that_works_and_the_hint_says_when_none_does():
    rng = np.random.default_rng(0)
    views = torch.from_numpy(rng.integers(0, 256, (20, 726), dtype=np.uint8))
    fine = InfoMax(726, seed=0, n_hidden=30, learning_rate=0.01)
    assert fine.stable_rate(views) == 0.01           # a rate that works is its own answer
    wild = InfoMax(726, seed=0, learning_rate=1.0)   # eta * N_H = 726
    assert wild.stable_rate(views, halvings=2) is None
    rate = wild.stable_rate(views)
    assert rate is not None and rate < 0.25         # below the 2-halving search
    ok = InfoMax(726, seed=0, learning_rate=rate)
    ok.learn(views)
    assert torch.isfinite(ok.weights).all()
    wild.hint_halvings = 2                           # search only 1, 1/2 and 1/4
    with pytest.raises(ValueError, match=r"no rate down to 0.25 keeps W finite on these 20 "
                                         r"views from this start\)$"):
        wild.learn(views)


def test_protocol_sizes_state_dict_and_encoder_check():
    net = InfoMax(30, seed=5, n_hidden=10)
    assert isinstance(net, Readout)
    check_readout(net)
    assert net.size_bits() == 32 * 300
    enc = PerfectMemory(30)
    assert net.entropy_bound_bits(enc) == 32 * 300.0
    net.check_encoder(enc)
    with pytest.raises(ValueError, match=r"^readout.n_kc=30 is invalid: must be equal to "
                                         r"encoder.n_out=31$"):
        net.check_encoder(PerfectMemory(31))
    x = torch.rand(3, 30)
    net.learn(x)
    other = InfoMax(30, seed=6, n_hidden=10)
    other.load_state_dict(net.state_dict())          # the learned W and count travel
    assert torch.equal(other.weights, net.weights) and other.n_learned == 3
    assert torch.equal(other.novelty(x), net.novelty(x))


def test_binary_codes_are_read_as_floats():
    from mbnav.models import FlyHash

    mb = MushroomBody(FlyHash(726, 400, seed=0), InfoMax(400, seed=0, learning_rate=1e-3))
    rng = np.random.default_rng(0)
    views = rng.integers(0, 256, (10, 726), dtype=np.uint8)
    mb.learn(views[:5])
    d = mb.novelty(views).numpy()
    assert d[:5].max() < d[5:].min()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"n_kc": 0}, r"^n_kc=0 is invalid: must be an integer >= 1$"),
    ({"n_kc": 10, "n_hidden": 0}, r"^n_hidden=0 is invalid: must be an integer in \[1, 100000\]$"),
    ({"n_kc": 10, "learning_rate": -1}, r"^learning_rate=-1 is invalid: must be a finite number "
                                        r"in \(0, 1\]$"),
    ({"n_kc": 10, "passes": 0}, r"^passes=0 is invalid: must be an integer in \[1, 1000\]$"),
    ({"n_kc": 10, "seed": -1}, r"^seed=-1 is invalid: must be an integer in \[0, 4294967295\]$"),
])
def test_bad_constructor_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        InfoMax(**kwargs)


@pytest.mark.parametrize(("override", "message"), [
    ("readout.learning_rate=-1", r"^readout.learning_rate=-1(\.0)? is invalid: must be a finite "
                                 r"number in \(0, 1\]$"),
    ("readout.n_hidden=0", r"^readout.n_hidden=0 is invalid: must be an integer in "
                           r"\[1, 100000\] \(hidden units\), or null for readout.n_kc$"),
    ("readout.passes=0", r"^readout.passes=0 is invalid: must be an integer in \[1, 1000\]"),
    ("readout.passes=1001", r"^readout.passes=1001 is invalid: must be an integer in \[1, 1000\]"),
    ("readout.learning_rate=1.5", r"^readout.learning_rate=1.5 is invalid: must be a finite "),
    ("readout.seed=3", r"^readout.seed=3 is invalid: must be left unset \(\?\?\?\)"),
    ("+readout.eta=1", r"^readout.eta=1 is invalid"),
])
def test_bad_keys_give_one_line_errors(override, message):
    from mbnav.config import validate

    with pytest.raises(ValueError, match=message) as err:
        validate(compose(["encoder=perfect", "readout=infomax", override]))
    assert "\n" not in str(err.value)


def test_build_model_fills_width_and_seed():
    cfg = compose(["encoder=perfect", "readout=infomax", "readout.n_hidden=50"])
    a, b = build_model(cfg, 726, seed=7), build_model(cfg, 726, seed=8)
    assert isinstance(a.readout, InfoMax)
    assert (a.readout.n_kc, a.readout.n_hidden, a.readout.seed) == (726, 50, 7)
    assert torch.equal(a.readout.weights, build_model(cfg, 726, seed=7).readout.weights)
    assert not torch.equal(a.readout.weights, b.readout.weights)


def test_run_encoder_perfect_readout_infomax_end_to_end(tmp_path):
    cfg = compose(["encoder=perfect", "readout=infomax", "route=living", "trials=2",
                   f"cache_dir={tmp_path / 'cache'}"])
    out = run(cfg, tmp_path / "run")
    assert len(out["rows"]) == 2
    df = pd.read_csv(tmp_path / "run" / "trials.csv")
    assert list(df["readout._target_"].unique()) == ["mbnav.models.InfoMax"]
    assert list(df["readout.seed"]) == [cfg.seed, cfg.seed + 1]      # its own W per trial
    assert (df["readout.n_kc"] == 726).all()
    assert (df["memory_bits"] == 32 * 726 * 726).all()
    assert (df["entropy_bound_bits"] == 32 * 726 * 726).all()
    assert np.isfinite(df["final_distance"]).all()


@pytest.fixture(scope="module")
def paper_views(tmp_path_factory):
    """The 25 training views of the paper route (world seed 0) and, at 5 of its snapshot
    poses, the middle field rendered at headings -90..90 deg (10 deg steps)."""
    from mbnav.nav import Vision, get_route, train
    from mbnav.sim import Simulation

    with Simulation(0) as sim:
        vision = Vision()
        tr = train(sim, get_route("paper"), vision, cache_dir=tmp_path_factory.mktemp("cache"))
        ridf = [np.stack([vision.fields(sim.render_at(x, y, th + np.radians(o)))["middle"]
                          for o in range(-90, 91, 10)])
                for x, y, th in tr.snapshot_poses[2:22:4]]
    return tr.views, ridf
