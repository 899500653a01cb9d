"""mbnav's worlds as a Gymnasium environment: follow a learned route from a noisy start.

    import gymnasium as gym, mbnav.env                  # importing registers the id
    env = gym.make("mbnav/RouteFollowing-v0", world="tussocks")   # or "mbnav.env:mbnav/..."
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

An episode is one closed-loop trial of :func:`mbnav.nav.run_trial`: the world, the route and
every default (noise, speeds, duration, camera, vision) come from the app's composed config
(:func:`mbnav.experiment.compose`), so
``overrides`` take the same strings as ``python -m mbnav.run``.
The route is driven once at construction (:func:`mbnav.nav.train`; ``env.unwrapped.training``
holds its views, path and end), and it is what reward and distances are measured against.

* **observation** ``Dict``: ``view`` (size, size) uint8, the blurred grey view the mushroom body
  sees (33×33), and its ``left`` / ``middle`` / ``right`` fields (size·field_width,) uint8 (726
  PNs), from the render with the image noise added (:class:`mbnav.nav.Vision`).
* **action** ``Box`` float64 (v m/s, ω rad/s, counter-clockwise positive) within ±(0.696 m/s,
  3.97 rad/s), the Freight's one action unit each (:data:`mbnav.nav.route.PAPER_V_UNIT`,
  ``PAPER_W_UNIT``), widened to ``trial.v_test`` and ``steering.alpha`` (lateral steering) if
  those are larger.
  Actions outside the box are clipped to it; the motor noise is added to ω after that, and the
  wheel noise (``noise.wheel``, ``wheel_gain``, ``wheel_bias``) perturbs the wheels' speeds.
* **reward**: the progress of the step, the increase of the arc length (m) of the route point
  nearest the robot; an episode's return is how far along the route it got, minus where it began.
* **terminated**: the robot is within ``goal_radius`` (default its own radius, 0.28 m) of the
  route's end (``end_at_goal``), touches anything but the floor (``end_on_collision``), or leaves
  the world's bounds.
  **truncated**: the trial's duration (``trial.duration``, default route length / v_test) ran out.
* **info**: ``t``, ``x``, ``y``, ``theta``, ``v``, ``omega`` (the command applied, noise included),
  ``distance_to_route``, ``distance_to_goal``, ``progress`` (m), ``collisions`` (names newly
  touched this step), ``n_collisions``, ``success`` (distance to goal < ``trial.success_radius``,
  the app's scoring) and ``goal_reached``.
* **test conditions**: the visual noise keys (``noise.light_angle``, ``ambient``,
  ``camera_height``) change the camera after the route is driven, for every observation and
  render (:meth:`RouteFollowingEnv.training_camera` puts training's back for a while: the
  agent's teaching uses it); the neural ones (``noise.pn``, ``kc_swap``) are the model's, so
  :class:`MushroomBodyAgent` applies them, and the observations have none (:mod:`mbnav.nav.noise`).
* **seeds**: the start-pose, image and motor noise are drawn from ``np_random`` in the order
  run_trial draws them, and the wheel and neural noise from its child (``np_random.spawn``, one
  per reset) as run_trial's, so ``end_at_goal=False, end_on_collision=False`` and the same generator
  (``reset(seed=s)`` or ``env.unwrapped.np_random = np.random.default_rng([seed, i])``) give
  run_trial's trajectory bit for bit (:class:`MushroomBodyAgent`, :func:`run_episode`).
  ``reset(options={"start": (x, y, θ)})`` starts exactly there (no start noise drawn). Each
  reset first drops the contact points Bullet keeps across a teleport, so an episode depends on
  its seed and actions only, not on the episodes before it.
* ``render_mode="rgb_array"``: :meth:`RouteFollowingEnv.render` returns the camera's RGB frame
  (render_size², without image noise).
"""

from __future__ import annotations

from contextlib import ExitStack, contextmanager
from pathlib import Path

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from mbnav.config import fail, fence

ENV_ID = "mbnav/RouteFollowing-v0"
#: The worlds and the route each one follows unless told otherwise.
DEFAULT_ROUTES = {"apartment_textured": "paper", "apartment": "paper",
                  "tussocks": "tussock_east"}


def _names(group: str) -> list[str]:
    from mbnav.experiment import CONF_DIR

    return sorted(p.stem for p in (Path(CONF_DIR) / group).glob("*.yaml"))


class RouteFollowingEnv(gym.Env):
    """Route following in one of mbnav's worlds; see the module docstring."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, world: str = "apartment_textured", route: str | None = None,
                 world_seed: int = 0, *, noise: dict | None = None, v_test: float | None = None,
                 duration: float | None = None, success_radius: float | None = None,
                 goal_radius: float | None = None, end_at_goal: bool = True,
                 end_on_collision: bool = True,
                 overrides: list[str] | tuple[str, ...] = (), render_mode: str | None = None):
        from mbnav.config.validation import validate
        from mbnav.experiment import build_sim, compose, scaled_route, training_views, v_test_for
        from mbnav.nav import Noise, Vision
        from mbnav.nav.noise import camera_for_test, check_camera_height
        from mbnav.nav.route import PAPER_V_UNIT, PAPER_W_UNIT

        if world not in DEFAULT_ROUTES:
            raise fail("world", world, f"one of {', '.join(DEFAULT_ROUTES)}")
        route = DEFAULT_ROUTES[world] if route is None else route
        if route not in _names("route"):
            raise fail("route", route, f"one of {', '.join(_names('route'))}")
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise fail("render_mode", render_mode, "None or 'rgb_array'")
        for key, flag in (("end_at_goal", end_at_goal), ("end_on_collision", end_on_collision)):
            if not isinstance(flag, bool):
                raise fail(key, flag, "True or False")
        for o in overrides:
            if str(o).lstrip("+~").split("=")[0] in ("world", "route", "world.name",
                                                     "world.seed", "route.name"):
                raise fail("overrides", o, "free of the world and the route (pass world=, "
                           "route=, world_seed= to the env)")
        cfg = compose([f"world={world}", f"route={route}", *overrides])
        cfg.world.seed = fence("world.seed", world_seed, "world_seed")
        for key, value in (noise or {}).items():
            if key not in cfg.noise:
                raise fail("noise", key, f"a dict with keys among {', '.join(cfg.noise)}")
            cfg.noise[key] = fence(f"noise.{key}", value, f"noise.{key}")
        for key, value in (("v_test", v_test), ("duration", duration),
                           ("success_radius", success_radius)):
            if value is not None:
                cfg.trial[key] = fence(f"trial.{key}", value, key)
        validate(cfg)
        self.cfg, self.render_mode = cfg, render_mode
        self.end_at_goal, self.end_on_collision = end_at_goal, end_on_collision
        self.noise, self.vision = Noise(**cfg.noise), Vision(**cfg.vision)
        check_camera_height(self.noise, cfg.camera.camera_height)
        self._extra = None          # the wheel and neural noise's generator (reset spawns it)
        self.sim = build_sim(cfg)
        try:
            scaled, v_train = scaled_route(cfg, cfg.physics.control_dt)
            self.training = training_views(cfg, self.sim, scaled, self.vision, v_train)
        except Exception:
            self.sim.close()
            raise
        self._view = ExitStack()    # the test's camera from here on
        self._view.enter_context(camera_for_test(self.sim, self.noise))
        # as mbnav.run: trial.v_test null = 0.4 v_train, trial.duration null = length / v_test
        self.v_test = v_test_for(cfg, v_train)
        self.duration = (self.training.length / self.v_test if cfg.trial.duration is None
                         else float(cfg.trial.duration))
        self.max_steps = max(1, int(round(self.duration / self.sim.control_dt)))
        self.success_radius = float(cfg.trial.success_radius)
        self.goal_radius = (self.sim.robot.base_radius if goal_radius is None
                            else fence("trial.success_radius", goal_radius, "goal_radius"))
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.sim.control_dt}
        self.path = np.asarray(self.training.path[:, 1:3], float)
        far = np.hypot(*(self.path - self.path[0]).T).argmax()
        self._park = tuple(float(v) for v in self.training.path[far, 1:4])
        self.goal = np.asarray(self.training.end, float)
        n, n_pn = self.vision.size, self.vision.n_pn
        grey = {"view": spaces.Box(0, 255, (n, n), np.uint8)}
        grey |= {k: spaces.Box(0, 255, (n_pn,), np.uint8) for k in ("left", "middle", "right")}
        self.observation_space = spaces.Dict(grey)
        high = np.array([max(PAPER_V_UNIT, self.v_test),
                         max(PAPER_W_UNIT, float(cfg.steering.get("alpha", 0.0)))])
        self.action_space = spaces.Box(-high, high, dtype=np.float64)
        self._steps, self._progress, self._hits = 0, 0.0, 0

    # ---- Gymnasium API -------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        from mbnav.config import check_finite
        from mbnav.nav.noise import stream
        from mbnav.nav.trial import place_start

        super().reset(seed=seed)
        self._extra = stream(self.noise, self.np_random)
        self._forget_contacts()
        start = (options or {}).get("start")
        if start is None:
            place_start(self.sim, self.training, self.noise, self.np_random)
        elif len(start) != 3:
            raise fail("options['start']", start, "(x, y, theta)")
        else:
            self.sim.reset(*(check_finite("options['start']", v) for v in start))
        self._steps, self._hits = 0, 0
        dist, self._progress = self._where()
        return self._observe(), self._info(0.0, 0.0, [], dist)

    def step(self, action):
        from mbnav.nav.noise import wheel_perturbation
        from mbnav.nav.trial import motor_noise

        a = np.asarray(action, float)
        if a.shape != (2,) or not np.isfinite(a).all():
            raise fail("action", action, "two finite numbers (v m/s, omega rad/s)")
        v, w = np.clip(a, self.action_space.low, self.action_space.high).tolist()
        w += motor_noise(self.noise, self.np_random)
        if self._extra is None and self.noise.wheel + self.noise.wheel_gain > 0:
            raise fail("env.step", "before reset", "after env.reset() (the wheel noise's "
                       "generator is drawn there)", as_typed=True)
        gain, offset = wheel_perturbation(self.noise, self._extra)
        hits = self.sim.step(v, w, wheel_gain=gain, wheel_offset=offset)
        self._steps += 1
        self._hits += len(hits)
        dist, progress = self._where()
        reward, self._progress = progress - self._progress, progress
        info = self._info(v, w, hits, dist)
        x, y, _ = self.sim.pose()
        terminated = ((self.end_at_goal and info["goal_reached"])
                      or (self.end_on_collision and bool(hits))
                      or not self.sim.world.inside(x, y, self.sim.robot.base_radius))
        truncated = not terminated and self._steps >= self.max_steps
        return self._observe(), reward, terminated, truncated, info

    def render(self):
        return self.sim.render() if self.render_mode == "rgb_array" else None

    def close(self):
        if getattr(self, "_view", None) is not None:
            self._view.close()
        if getattr(self, "sim", None) is not None:
            self.sim.close()

    @contextmanager
    def training_camera(self):
        """Training's camera (light, ambient, height) within the block, the test's after."""
        from mbnav.nav.noise import camera_for_test

        self._view.close()
        try:
            yield self.sim.camera
        finally:
            self._view = ExitStack()
            self._view.enter_context(camera_for_test(self.sim, self.noise))

    # ---- helpers -------------------------------------------------------------------------------
    def _forget_contacts(self) -> None:
        """Drop the contact points Bullet keeps across a teleport.

        Bullet keeps a contact point while both of its ends stay within 2 cm, so after a
        teleport to about where the robot was (a reset right after a step at the start, as
        check_env does) the old points take part in the next step, and its result depends on what
        ran before. One collision pass at a training pose far from the start drops them: then a
        reset steps as in a fresh simulation, and as run_trial's trials do (they end far from
        their start)."""
        import pybullet as p

        self.sim.robot.place(*self._park)
        p.performCollisionDetection(physicsClientId=self.sim.client)

    def _observe(self) -> dict:
        from mbnav.nav.trial import noisy_render

        view = self.vision.process(noisy_render(self.sim, self.noise, self.np_random))
        return {"view": view, **self.vision.split(view)}

    def _where(self) -> tuple[float, float]:
        """Distance (m) to the route and arc length (m) of its nearest point."""
        from mbnav.nav.geometry import project

        x, y, _ = self.sim.pose()
        dist, s = project(np.array([[x, y]]), self.path)
        return float(dist[0]), float(s[0])

    def _info(self, v: float, w: float, hits: list[str], dist: float) -> dict:
        x, y, th = self.sim.pose()
        to_goal = float(np.hypot(x - self.goal[0], y - self.goal[1]))
        return {"t": self._steps * self.sim.control_dt, "x": x, "y": y, "theta": th, "v": v,
                "omega": w, "distance_to_route": dist, "distance_to_goal": to_goal,
                "progress": self._progress, "collisions": list(hits),
                "n_collisions": self._hits, "success": to_goal < self.success_radius,
                "goal_reached": to_goal < self.goal_radius}


class MushroomBodyAgent:
    """mbnav's controller as a policy on the env's observations: ``model`` (a MushroomBody)
    learns the route's views from ``env.unwrapped.training`` (as run_trial does), then each call
    returns (v_test, ω) with ω from the steering policy (:mod:`mbnav.nav.steering`) given the
    novelties of the left and right fields: ``steering``, or the lateral law at gain ``alpha``,
    or by default the env's config's ``steering=`` (:func:`mbnav.experiment.build_steering`). A
    policy that scans (``steering=scan``) renders through the env's simulator, as run_trial
    does; call :meth:`reset` at each episode's start (:func:`run_episode` does). The env's
    neural noise (``noise.pn``, ``noise.kc_swap``) acts on the model's test views here, drawn
    as run_trial draws it (:class:`mbnav.nav.noise.NeuralNoise`); the views are taught under
    training's camera."""

    def __init__(self, model, env, alpha: float | None = None, steering=None):
        from mbnav.nav.noise import check_neural
        from mbnav.nav.training import teach
        from mbnav.nav.trial import steering_policy

        self.model, self.env = model, env.unwrapped
        check_neural(self.env.noise, model)
        if steering is None and alpha is None:
            from mbnav.experiment import build_steering

            steering = build_steering(self.env.cfg)
        self.steering = steering_policy(steering, alpha)
        with self.env.training_camera():
            teach(model, self.env.training, self.env.sim, self.env.vision)
        self.reset()

    @classmethod
    def from_config(cls, env, seed: int = 0) -> MushroomBodyAgent:
        """The app's model for the env's config (``encoder=``, ``readout=`` overrides), encoder
        seed ``seed`` (the app's trial i uses ``seed + i``)."""
        from mbnav.experiment import build_model

        return cls(build_model(env.unwrapped.cfg, env.unwrapped.vision.n_pn, seed), env)

    def reset(self) -> None:
        self._k = 0
        self.steering.reset()
        self.d_left = self.d_right = float("nan")

    def __call__(self, obs: dict) -> np.ndarray:
        from mbnav.nav.noise import wrap
        from mbnav.nav.trial import novelties

        brain = wrap(self.model, self.env.noise, self.env._extra)  # model, or under its noise
        if brain is not self.model and self.env._extra is None:
            raise fail("env", "not reset", "reset before the agent's first call (the neural "
                       "noise's generator is drawn there)", as_typed=True)
        d = novelties(brain, np.stack([obs["left"], obs["right"]]))
        self.d_left, self.d_right = float(d[0]), float(d[1])
        w = self.steering.omega(self._k, self.d_left, self.d_right, self.env.sim, brain,
                                self.env.vision)
        self._k += 1
        return np.array([self.env.v_test, w])


def run_episode(env, policy, *, seed: int | None = None, options: dict | None = None) -> dict:
    """One episode of ``policy(obs) -> action``; returns arrays t, x, y, theta (the start and the
    pose after each step), v, omega (the commands applied), reward, and the last info."""
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    rows, cmds, rewards = [info], [], []
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        rows.append(info)
        cmds.append((info["v"], info["omega"]))
        rewards.append(reward)
        done = terminated or truncated
    out = {k: np.array([r[k] for r in rows]) for k in ("t", "x", "y", "theta")}
    cmds = np.array(cmds, float).reshape(-1, 2)
    return {**out, "v": cmds[:, 0], "omega": cmds[:, 1], "reward": np.array(rewards),
            "info": info}


if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="mbnav.env:RouteFollowingEnv")
