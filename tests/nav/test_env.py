"""The Gymnasium environment (mbnav.env) over the real worlds, Simulation and models.

The flat apartment keeps the default tests fast; ``check_env`` on the textured apartment and on
the tussock field is slow-marked (a tussock env plans its route and builds its field: ~12 s each,
and check_env makes three).
"""

import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env

from mbnav.env import DEFAULT_ROUTES, ENV_ID, MushroomBodyAgent, RouteFollowingEnv, run_episode
from mbnav.experiment import build_model, build_sim, build_steering
from mbnav.nav import Noise, run_trial
from mbnav.nav.route import PAPER_V_UNIT, PAPER_W_UNIT

torch.set_num_threads(1)
NORMALIZE = "symmetric and normalized space"   # check_env's advice for a Box in physical units


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return f"cache_dir={tmp_path_factory.mktemp('env_cache')}"


@pytest.fixture(scope="module")
def env(cache):
    e = gym.make(ENV_ID, world="apartment", overrides=[cache, "encoder.n_kc=500"])
    yield e
    e.close()


def checked(e) -> list[str]:
    """check_env(e); returns its warnings other than the Box-normalisation advice."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(e)
    return [str(w.message) for w in caught if NORMALIZE not in str(w.message)]


def test_check_env_flat_apartment(env):
    assert checked(env.unwrapped) == []


@pytest.mark.slow
@pytest.mark.parametrize("world", ["apartment_textured", "tussocks"])
def test_check_env_other_worlds(world, cache):
    e = gym.make(ENV_ID, world=world, overrides=[cache])
    try:
        assert checked(e.unwrapped) == []
        assert e.unwrapped.training.route.name == DEFAULT_ROUTES[world]
    finally:
        e.close()


def test_spaces_defaults_and_module_syntax(env, cache):
    base = env.unwrapped
    assert base.cfg.route.name == "paper" and base.cfg.world.name == "apartment"
    obs = env.observation_space
    assert obs["view"].shape == (33, 33) and obs["left"].shape == (726,)
    assert all(obs[k].dtype == np.uint8 for k in ("view", "left", "middle", "right"))
    np.testing.assert_array_equal(env.action_space.high, [PAPER_V_UNIT, PAPER_W_UNIT])
    # the app's defaults, read from the composed config
    assert base.noise == Noise(start_pose=0.05, start_heading=0.035, motor=0.02, image=0.0)
    assert base.v_test == pytest.approx(0.4 * 0.348, rel=1e-3)
    assert base.max_steps == round(base.training.length / base.v_test / 0.1)
    other = gym.make("mbnav.env:" + ENV_ID, world="apartment", world_seed=2, v_test=0.3,
                     noise={"motor": 0.0}, overrides=[cache])
    try:
        assert other.unwrapped.cfg.world.seed == 2 and other.unwrapped.noise.motor == 0.0
        assert other.unwrapped.v_test == 0.3
    finally:
        other.close()


def test_seeded_reset_observation_and_render(cache):
    e = RouteFollowingEnv(world="apartment", render_mode="rgb_array", overrides=[cache])
    try:
        a, info_a = e.reset(seed=5)
        b, info_b = e.reset(seed=5)
        c, info_c = e.reset(seed=6)
        assert all(np.array_equal(a[k], b[k]) for k in a) and info_a == info_b
        assert (info_a["x"], info_a["y"]) != (info_c["x"], info_c["y"])
        np.testing.assert_array_equal(c["middle"], c["view"][:, 5:27].reshape(-1))
        frame = e.render()
        assert frame.shape == (48, 48, 3) and frame.dtype == np.uint8
        np.testing.assert_array_equal(e.vision.process(frame), c["view"])   # no image noise
        start = e.training.start
        _, info = e.reset(options={"start": start})
        assert (info["x"], info["y"]) == pytest.approx(start[:2], abs=1e-3)
    finally:
        e.close()


def test_random_agent_reward_is_progress(env):
    env.action_space.seed(0)
    ep = run_episode(env, lambda obs: env.action_space.sample(), seed=0)
    info = ep["info"]
    assert len(ep["reward"]) >= 1 and info["t"] == pytest.approx(0.1 * len(ep["reward"]))
    _, info0 = env.reset(seed=0)
    assert ep["reward"].sum() == pytest.approx(info["progress"] - info0["progress"])
    assert np.abs(ep["v"]).max() <= PAPER_V_UNIT


def test_termination_truncation_and_collision(cache):
    e = RouteFollowingEnv(world="apartment", duration=0.5, overrides=[cache])
    try:
        e.reset(seed=0)
        for _ in range(5):
            *_, terminated, truncated, _ = e.step([0.0, 0.0])
        assert (terminated, truncated) == (False, True)     # the trial's 5 periods
        gx, gy = e.training.end
        e.reset(options={"start": (gx, gy + 0.1, -np.pi / 2)})
        *_, terminated, truncated, info = e.step([0.1, 0.0])
        assert terminated and info["goal_reached"] and info["success"]
    finally:
        e.close()
    e = RouteFollowingEnv(world="apartment", duration=20.0, noise={"motor": 0.0},
                          overrides=[cache])
    try:
        e.reset(options={"start": e.training.start})
        terminated = False
        for _ in range(200):   # the blind robot on the paper route runs into the dining table
            *_, terminated, truncated, info = e.step([PAPER_V_UNIT, 0.0])
            if terminated or truncated:
                break
        assert terminated and info["collisions"] and info["n_collisions"] == 1
        assert not info["goal_reached"]
    finally:
        e.close()


@pytest.mark.parametrize("world", ["apartment", "apartment_textured"])
def test_mushroom_body_through_env_is_run_trial(world, cache):
    """The same trial (model, start noise, image and motor noise) by run_trial and by the env."""
    noise = Noise(start_pose=0.05, start_heading=0.035, motor=0.05, image=6.0)
    e = RouteFollowingEnv(world=world, noise=vars(noise), duration=8.0, end_at_goal=False,
                          end_on_collision=False, overrides=[cache, "encoder.n_kc=500"])
    sim = build_sim(e.cfg)
    try:
        model = build_model(e.cfg, 726, seed=3)
        ref = run_trial(sim, model, e.training, vision=e.vision, v_test=e.v_test,
                        alpha=e.cfg.steering.alpha, duration=8.0, noise=noise,
                        rng=np.random.default_rng([0, 3]))
        agent = MushroomBodyAgent.from_config(e, seed=3)
        e.np_random = np.random.default_rng([0, 3])     # the app's trial 3 of seed 0
        ep = run_episode(e, agent)
    finally:
        sim.close()
        e.close()
    assert len(ep["omega"]) == len(ref.omega) == 80
    for k in ("x", "y", "theta", "v", "omega"):
        np.testing.assert_array_equal(ep[k], getattr(ref, k), err_msg=k)
    assert np.std(ref.omega) > 0.05 and ref.x[-1] != ref.x[0]


def test_steps_do_not_depend_on_earlier_episodes(cache):
    """A seeded reset and step give the same result after a collision, after a step from the
    start (check_env's sequence) and in a fresh env: Bullet's contact points are dropped."""
    e = RouteFollowingEnv(world="apartment_textured", duration=20.0, overrides=[cache])
    fresh = RouteFollowingEnv(world="apartment_textured", overrides=[cache])
    try:
        action = np.array([0.25, -3.5])
        fresh.reset(seed=123)
        want = fresh.step(action)[4]
        e.reset(options={"start": e.training.start})
        hit = False
        while not hit:           # blind, into the dining table
            hit = e.step([PAPER_V_UNIT, 0.0])[2]
        for _ in range(3):
            e.reset(seed=123)
            assert e.step(action)[4] == want
    finally:
        e.close()
        fresh.close()


def test_scanning_agent_is_run_trial(cache):
    e = RouteFollowingEnv(world="apartment", duration=3.0, end_at_goal=False,
                          end_on_collision=False,
                          overrides=[cache, "readout=mbon_scan", "encoder.n_kc=500"])
    sim = build_sim(e.cfg)
    try:
        model = build_model(e.cfg, 726, seed=1)
        ref = run_trial(sim, model, e.training, vision=e.vision, v_test=e.v_test,
                        steering=build_steering(e.cfg), duration=3.0, noise=e.noise,
                        rng=np.random.default_rng(7))
        ep = run_episode(e, MushroomBodyAgent.from_config(e, seed=1), seed=7)
    finally:
        sim.close()
        e.close()
    for k in ("x", "y", "theta", "omega"):
        np.testing.assert_array_equal(ep[k], getattr(ref, k), err_msg=k)
    assert ref.extra_renders > 0


@pytest.mark.parametrize("kwargs, message", [
    ({"world": "moon"}, "world='moon' is invalid: must be one of apartment_textured"),
    ({"route": "nowhere"}, "route='nowhere' is invalid: must be one of "),
    ({"noise": {"motor": -1.0}}, "noise.motor=-1.0 is invalid: must be a finite number in [0, 10]"),
    ({"noise": {"wind": 1.0}}, "noise='wind' is invalid: must be a dict with keys among"),
    ({"v_test": 0.0}, "v_test=0.0 is invalid: must be a finite number in (0, 2]"),
    ({"world_seed": -1}, "world_seed=-1 is invalid: must be an integer in [0, "),
    ({"goal_radius": 0.0}, "goal_radius=0.0 is invalid: must be a finite number in (0, 10]"),
    ({"render_mode": "human"}, "render_mode='human' is invalid: must be None or 'rgb_array'"),
    ({"end_on_collision": 1}, "end_on_collision=1 is invalid: must be True or False"),
    ({"overrides": ["world=tussocks"]}, "overrides='world=tussocks' is invalid: must be free"),
])
def test_bad_arguments_are_one_line_errors(kwargs, message, cache):
    with pytest.raises(ValueError) as err:
        RouteFollowingEnv(**{"world": "apartment", "overrides": [cache], **kwargs})
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_bad_action_is_a_one_line_error(env):
    env.reset(seed=0)
    for action in ([np.nan, 0.0], [0.1, 0.0, 0.0]):
        with pytest.raises(ValueError, match=r"^action=.* is invalid: must be two finite"):
            env.unwrapped.step(action)
