"""The physical, visual and neural noise keys (mbnav.nav.noise) on real trials: at 0 a trial is
today's bit for bit, above 0 each one changes what it should, seeded.

One flat-apartment simulation and one training run (the paper route) are shared by the module;
trials are cut to a few seconds.
"""

import json
import math

import numpy as np
import pytest
import torch

from mbnav.models import LSH, FlyHash, MushroomBody, PerfectMemory, StoredMemory
from mbnav.nav import (
    V_TEST,
    LateralSteering,
    Noise,
    ScanSteering,
    Vision,
    get_route,
    run_trial,
    train,
)
from mbnav.nav import noise as nn_
from mbnav.nav.route import PAPER_ALPHA
from mbnav.nav.trial import _novelty, motor_noise, noisy_render, place_start
from mbnav.sim import Simulation
from mbnav.sim.camera import Camera

torch.set_num_threads(1)

NEW = {"wheel": 0.5, "wheel_gain": 0.1, "wheel_bias": 0.2, "light_angle": 60.0, "ambient": -0.2,
       "camera_height": 0.2, "pn": 8.0, "kc_swap": 0.2}
OLD = {"start_pose": 0.05, "start_heading": 0.03, "motor": 0.05, "image": 2.0}


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    sim = Simulation(0, world="apartment")
    vision = Vision()
    training = train(sim, get_route("paper"), vision, cache_dir=tmp_path_factory.mktemp("cache"))
    yield sim, vision, training
    sim.close()


def flyhash(seed=0):
    return MushroomBody(FlyHash(726, 1000, kappa=0.1, seed=seed), StoredMemory())


def perfect():
    return MushroomBody(PerfectMemory(726), StoredMemory())


def trial(setup, model=None, duration=2.0, alpha=PAPER_ALPHA, seed=0, **noise):
    sim, vision, tr = setup
    return run_trial(sim, model or flyhash(), tr, vision=vision, v_test=V_TEST, alpha=alpha,
                     duration=duration, noise=Noise(**noise), rng=np.random.default_rng(seed))


def same(a, b) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in a.arrays())


# ---- the defaults ------------------------------------------------------------------------------
def test_zero_keys_are_todays_trial_bit_for_bit(setup):
    """All new keys 0 (with the start, ω and pixel noise on): run_trial gives the trajectory of
    the loop as it was written before them (the same pieces, ``sim.step(v, ω)``, one rng)."""
    sim, vision, tr = setup
    old = Noise(**OLD)
    res = trial(setup, **OLD, **{k: 0.0 for k in NEW})
    model, rng = flyhash(), np.random.default_rng(0)
    model.reset()
    model.learn(tr.views)
    place_start(sim, tr, old, rng)
    xs = [sim.pose()]
    steer = LateralSteering(PAPER_ALPHA)
    for k in range(len(res.omega)):
        f = vision.fields(noisy_render(sim, old, rng))
        dl, dr = _novelty(model, f["left"], f["right"])
        w = steer.omega(k, dl, dr, sim, model, vision)
        sim.step(V_TEST, w + motor_noise(old, rng))
        xs.append(sim.pose())
    np.testing.assert_array_equal(np.array(xs), np.c_[res.x, res.y, res.theta])
    assert nn_.stream(old, rng) is None and nn_.wrap(model, old, None) is model  # fast path kept
    assert nn_.wheel_perturbation(old, None) == (None, None)


def test_the_new_keys_draw_apart_from_the_old_ones(setup):
    """The start pose, first render's pixel noise and ω noise are the same whatever the new keys
    are: they draw from a child of the trial's generator."""
    base, noisy = trial(setup, **OLD), trial(setup, **OLD, **NEW)
    assert (base.x[0], base.y[0], base.theta[0]) == (noisy.x[0], noisy.y[0], noisy.theta[0])
    assert not same(base, noisy)
    again = trial(setup, **OLD, **NEW)
    assert same(noisy, again)                                   # seeded: same seed, same trial
    assert not same(noisy, trial(setup, seed=1, **OLD, **NEW))


# ---- physical ----------------------------------------------------------------------------------
@pytest.mark.parametrize("bias", [0.2, -0.2])
def test_wheel_bias_curves_the_blind_robot(setup, bias):
    """ω = 0 (blind): b > 0 speeds the right wheel, the robot turns left at about v·b/L."""
    sim = setup[0]
    res = trial(setup, alpha=0.0, duration=3.0, wheel_bias=bias)
    straight = trial(setup, alpha=0.0, duration=3.0)
    assert np.all(res.omega == 0.0)
    turned = res.theta[-1] - straight.theta[-1]
    want = V_TEST * bias / sim.robot.axle_track * 3.0
    assert math.copysign(1, turned) == math.copysign(1, bias)
    assert abs(turned - want) < 0.25 * abs(want), (turned, want)


def test_wheel_noise_and_gain_draws():
    """n ~ N(0, σ) rad/s per wheel, g ~ N(0, σ_g): measured over 20,000 periods."""
    rng = np.random.default_rng(5)
    noise = Noise(wheel=0.4, wheel_gain=0.1, wheel_bias=0.2)
    draws = [nn_.wheel_perturbation(noise, rng) for _ in range(20_000)]
    gain = np.array([g for g, _ in draws])
    offset = np.array([o for _, o in draws])
    np.testing.assert_allclose(offset.std(0), 0.4, rtol=0.03)
    np.testing.assert_allclose(offset.mean(0), 0.0, atol=0.02)
    np.testing.assert_allclose(gain.mean(0), [0.9, 1.1], atol=0.003)
    np.testing.assert_allclose(gain.std(0), [0.09, 0.11], rtol=0.03)
    assert abs(np.corrcoef(offset.T)[0, 1]) < 0.03      # independent wheels
    bias = nn_.wheel_perturbation(Noise(wheel_bias=-0.5), None)  # fixed, no draw
    assert bias == ((1.25, 0.75), None)


@pytest.mark.parametrize("key", ["wheel", "wheel_gain"])
def test_wheel_noise_turns_the_blind_robot_at_random(setup, key):
    runs = [trial(setup, alpha=0.0, duration=3.0, seed=s, **{key: 0.5 if key == "wheel"
                                                            else 0.2}) for s in range(3)]
    straight = trial(setup, alpha=0.0, duration=3.0)
    ends = [r.theta[-1] - straight.theta[-1] for r in runs]
    assert len(set(ends)) == 3 and max(map(abs, ends)) > 0.01, ends


# ---- visual ------------------------------------------------------------------------------------
def test_camera_changes_render_and_are_put_back(setup):
    sim, _, tr = setup
    pose = tr.snapshot_poses[5]
    clean = sim.render_at(*pose)
    cam = sim.camera
    with cam.changed(light_angle_deg=90.0):
        turned = sim.render_at(*pose)
        assert cam.light_direction == pytest.approx((-0.3, 0.5, 0.8))
    with cam.changed(ambient=0.3):
        bright = sim.render_at(*pose)
    with cam.changed(ambient=-0.3):
        dark = sim.render_at(*pose)
    with cam.changed(height=0.3):
        high = sim.render_at(*pose)
    other = Camera(sim.client, cam.size, cam.fov_deg, cam.height + 0.3)
    np.testing.assert_array_equal(high, other.render(*pose))     # as a camera built that high
    assert not np.array_equal(turned, clean) and not np.array_equal(high, clean)
    assert bright.mean() > clean.mean() + 10 > dark.mean() + 20
    np.testing.assert_array_equal(sim.render_at(*pose), clean)   # all put back
    with pytest.raises(RuntimeError), cam.changed(light_angle_deg=30, ambient=0.1, height=0.1):
        raise RuntimeError
    assert (cam.light_direction, cam.ambient, cam.height) == ((0.5, 0.3, 0.8), 0.85, 0.6)


@pytest.mark.parametrize("key,value", [("light_angle", 120.0), ("ambient", 0.3),
                                       ("camera_height", 0.3)])
def test_visual_keys_change_the_test_not_the_training(setup, key, value):
    """The test's novelties change; the model is taught today's views (perfect memory stores
    them as they are), and afterwards the camera, its settings (the cache key) and a fresh
    training run's views are today's."""
    sim, vision, tr = setup
    before = sim.settings()
    model = perfect()
    res = trial(setup, model=model, duration=1.0, **{key: value})
    np.testing.assert_array_equal(model.readout.items(), tr.views.astype(np.float32))
    base = trial(setup, model=perfect(), duration=1.0)
    assert res.d_left[0] != base.d_left[0] and res.d_right[0] != base.d_right[0]
    assert sim.settings() == before
    np.testing.assert_array_equal(train(sim, get_route("paper"), vision).views, tr.views)


def test_camera_height_out_of_range_is_refused(setup):
    """By run_trial, and by the config's check before anything is built (mbnav.run)."""
    from mbnav.config.validation import validate
    from mbnav.experiment import compose

    want = (r"^noise\.camera_height={} is invalid: must be such that camera\.camera_height \+ "
            r"noise\.camera_height lies in \(0, 3\] m \(camera\.camera_height={}\)$")
    with pytest.raises(ValueError, match=want.format(r"-0\.6", r"0\.6")):
        trial(setup, camera_height=-0.6)
    with pytest.raises(ValueError, match=want.format(r"2\.5", r"0\.6")):
        validate(compose(["noise.camera_height=2.5"]))
    with pytest.raises(ValueError, match=want.format(r"-0\.3", r"0\.3")):
        validate(compose(["noise.camera_height=-0.3", "camera.camera_height=0.3"]))
    validate(compose(["noise.camera_height=-0.3"]))


# ---- neural ------------------------------------------------------------------------------------
def test_pn_noise_sd_is_measured_in_grey_levels():
    rng = np.random.default_rng(2)
    x = np.full((4, 726 * 10), 120, np.uint8)
    y = nn_.noisy_pns(x, 6.0, rng)
    assert y.dtype == np.uint8
    assert abs((y.astype(float) - x).std() - math.sqrt(36 + 1 / 12)) < 0.05
    edge = nn_.noisy_pns(np.array([[0, 255] * 1000], np.uint8), 30.0, rng)
    assert edge.min() == 0 and edge.max() == 255                      # clipped, not wrapped


def test_pn_noise_acts_on_test_views_through_the_fast_path(setup):
    """A trained view is novel under PN noise; with kc_swap 0 the wrapper's novelty is
    model.novelty of the perturbed views (FlyHash's fused path), equal to the plain path's."""
    _, _, tr = setup
    model = flyhash()
    model.learn(tr.views)
    noise = Noise(pn=10.0)
    views = tr.views[:2]
    d = nn_.wrap(model, noise, np.random.default_rng(3)).novelty(views)
    x = nn_.noisy_pns(views, 10.0, np.random.default_rng(3))
    assert model.fused_novelty(x) is not None
    np.testing.assert_array_equal(d.numpy(), model.novelty(x).numpy())
    model.fast_path = False
    np.testing.assert_array_equal(d.numpy(), model.novelty(x).numpy())
    assert d.min() > 0 and model.novelty(views).max() == 0


@pytest.mark.parametrize("fraction", [0.0, 0.05, 0.2, 0.5, 1.0])
def test_kc_swap_moves_exactly_round_f_k_winners(setup, fraction):
    """FlyHash: round(f·k) of the k winners become losers and as many losers winners; LSH keeps
    its own count of ones, flipping round(f·n₁) of them."""
    _, _, tr = setup
    rng = np.random.default_rng(4)
    for enc in (FlyHash(726, 1000, kappa=0.1, seed=1), LSH(726, 300, seed=1)):
        codes = enc(tr.views[:6]).numpy()
        out = nn_.swap_kcs(codes, fraction, rng)
        n1 = codes.sum(1)
        m = np.array([min(round(fraction * k), codes.shape[1] - k) for k in n1])
        np.testing.assert_array_equal(out.sum(1), n1)
        np.testing.assert_array_equal((codes & ~out).sum(1), m)
        np.testing.assert_array_equal((~codes & out).sum(1), m)
    assert m.max() > 0 or fraction == 0.0


def test_kc_swap_in_a_trial_and_its_refusal(setup):
    """A trained view's novelty under the swap is above 0 and at most 2·round(f·k) bits (the
    distance to its own stored code); trials change; perfect memory refuses."""
    _, _, tr = setup
    model = flyhash()
    model.learn(tr.views)
    d = nn_.wrap(model, Noise(kc_swap=0.1), np.random.default_rng(0)).novelty(tr.views[:3])
    assert d.min() > 0 and d.max() <= 2 * round(0.1 * 100)
    res, base = trial(setup, kc_swap=0.1), trial(setup)
    assert res.d_left[0] > 0 and not same(res, base)
    with pytest.raises(ValueError, match=r"^noise\.kc_swap=0\.1 is invalid: must be 0 with "
                       "encoder PerfectMemory"):
        trial(setup, model=perfect(), kc_swap=0.1)


def test_neural_noise_reaches_the_steerings_views(setup):
    """The steering policy gets the model under the noise (a scan's views are perturbed too);
    without neural noise, the model itself."""
    sim, vision, tr = setup

    class Probe(LateralSteering):
        def omega(self, k, d_left, d_right, sim, model, vision):
            self.seen.append(model)
            return super().omega(k, d_left, d_right, sim, model, vision)

    for noise, kind in ((Noise(), MushroomBody), (Noise(pn=5.0), nn_.NeuralNoise)):
        probe = Probe(PAPER_ALPHA)
        probe.seen = []
        run_trial(sim, flyhash(), tr, vision=vision, v_test=V_TEST, steering=probe,
                  duration=0.3, noise=noise)
        assert len(probe.seen) == 3 and all(type(m) is kind for m in probe.seen)
    model = flyhash()
    model.learn(tr.views)
    scan = ScanSteering(every=1, arc_deg=90.0, samples=9)
    sim.reset(*tr.snapshot_poses[4])
    clean = scan.best_offset(sim, model, vision)
    noisy = [scan.best_offset(sim, nn_.NeuralNoise(model, Noise(pn=120.0),
                                                   np.random.default_rng(s)), vision)
             for s in range(4)]
    assert clean == 0.0 and any(o != clean for o in noisy), (clean, noisy)


# ---- the fence, the env, old folders ------------------------------------------------------------
@pytest.mark.parametrize("key", sorted(NEW))
@pytest.mark.parametrize("value", [float("nan"), float("inf"), 1e12, -1e12])
def test_new_keys_are_fenced(key, value):
    with pytest.raises(ValueError, match=rf"^noise\.{key}=.* is invalid: must be a finite number "
                       r"in \[-?[\d.]+, [\d.]+\] \(.+\)$"):
        Noise(**{key: value})
    assert Noise(**{key: 0}) == Noise()


def test_env_episode_is_run_trial_under_every_noise(tmp_path):
    """The Gymnasium env with every key on gives run_trial's trial bit for bit."""
    from mbnav.env import MushroomBodyAgent, RouteFollowingEnv, run_episode
    from mbnav.experiment import build_model, build_sim

    noise = Noise(**OLD, **NEW)
    e = RouteFollowingEnv(world="apartment", noise=vars(noise), duration=2.0, end_at_goal=False,
                          end_on_collision=False,
                          overrides=[f"cache_dir={tmp_path}", "encoder.n_kc=500"])
    sim = build_sim(e.cfg)
    try:
        ref = run_trial(sim, build_model(e.cfg, 726, seed=3), e.training, vision=e.vision,
                        v_test=e.v_test, alpha=e.cfg.steering.alpha, duration=2.0, noise=noise,
                        rng=np.random.default_rng([0, 3]))
        agent = MushroomBodyAgent.from_config(e, seed=3)
        e.np_random = np.random.default_rng([0, 3])
        ep = run_episode(e, agent)
        assert e.sim.camera.ambient == pytest.approx(0.65)
        assert e.sim.settings() != sim.settings()      # the test's camera
        with e.training_camera():
            assert e.sim.settings() == sim.settings()
    finally:
        sim.close()
        e.close()
    for k in ("x", "y", "theta", "v", "omega"):
        np.testing.assert_array_equal(ep[k], getattr(ref, k), err_msg=k)


def test_a_folder_without_the_new_keys_resumes(tmp_path):
    """A run folder written before the keys existed (config.json and rows lacking them) is the
    same config at their defaults: a rerun resumes it; one with a key set is refused."""
    from mbnav.experiment import compose, run

    common = ["world=apartment", "encoder.n_kc=300", "trial.duration=0.5", "figures=false",
              f"cache_dir={tmp_path / 'cache'}"]
    folder = tmp_path / "run"
    run(compose([*common, "trials=1"]), run_dir=folder)
    for path in [folder / "config.json", *(folder / "trials").glob("*.json")]:
        record = json.loads(path.read_text())
        tree = record.get("params", record)
        for key in NEW:
            del tree[f"noise.{key}"]
        path.write_text(json.dumps(record))
    out = run(compose([*common, "trials=2"]), run_dir=folder)
    assert out["computed"] == [1]
    with pytest.raises(ValueError, match="noise.wheel"):
        run(compose([*common, "trials=2", "noise.wheel=0.1"]), run_dir=folder)
