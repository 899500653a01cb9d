"""One test trial: start at the route's start, drive at constant v_test, steer by novelty.

Each control period k (t_k = k·control_dt):

    rgb   = render at the current pose (+ image noise, σ_image grey levels, clipped to [0, 255])
    d_L, d_R = model.novelty([left field, right field])
    ω_k   = steering.omega(k, d_L, d_R, ...) (+ motor noise σ_motor rad/s);  v_k = v_test
    sim.step(v_k, ω_k)   (the wheels' speeds perturbed by the wheel noise, if any)

The physical (wheel), visual (light, ambient, camera height) and neural (PN noise, KC swaps)
noise keys are :mod:`mbnav.nav.noise`'s: the visual and neural ones act on the test only, after
the model is taught; the camera is put back when the trial ends.

The steering policy (:mod:`mbnav.nav.steering`) is the lateral law ω = steer(d_L, d_R, α) of
:class:`~mbnav.nav.steering.LateralSteering` (``alpha=α`` is short for it; ``alpha = 0`` gives
the blind controller, ω = 0), or any other :class:`~mbnav.nav.steering.Steering`, e.g.
:class:`~mbnav.nav.scanning.ScanSteering`, which renders extra headings (``extra_renders``).
The model is reset and taught the training views first (:func:`mbnav.nav.training.teach`: the
middle fields, or the view sets its readout names), so a trial is self-contained.
The test lasts ``duration`` (default: training path length / v_test).
Noise is drawn from ``rng`` (a ``numpy.random.Generator``); with all noise zero a trial is
deterministic.

Arrays: t, x, y, theta hold T + 1 poses (the start and the pose after each period); v, omega,
d_left, d_right hold the T commands and the novelties they were computed from.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, fields

import numpy as np

from mbnav.config import fail, fence
from mbnav.nav import noise as _noise
from mbnav.nav.metrics import path_metrics
from mbnav.nav.steering import LateralSteering, Steering
from mbnav.nav.training import Training, teach
from mbnav.nav.vision import Vision


@dataclass(frozen=True)
class Noise:
    """Trial noise (all zero by default): ω noise σ (rad/s) per period, pixel noise σ (grey levels
    on the RGB render), start position σ (m, each axis) and start heading σ (rad); the wheels'
    noise σ (rad/s), gain σ and bias, the test's light turn (degrees), ambient change and camera
    height change (m), and the test views' PN noise σ (grey levels) and KC swap fraction
    (:mod:`mbnav.nav.noise`)."""

    motor: float = 0.0
    image: float = 0.0
    start_pose: float = 0.0
    start_heading: float = 0.0
    wheel: float = 0.0
    wheel_gain: float = 0.0
    wheel_bias: float = 0.0
    light_angle: float = 0.0
    ambient: float = 0.0
    camera_height: float = 0.0
    pn: float = 0.0
    kc_swap: float = 0.0

    def __post_init__(self):
        for f in fields(self):   # finite, in range
            object.__setattr__(self, f.name, fence(f"noise.{f.name}", getattr(self, f.name)))


@dataclass
class TrialResult:
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    d_left: np.ndarray
    d_right: np.ndarray
    collisions: list = field(default_factory=list)  # (t, body name) of each new contact
    metrics: dict = field(default_factory=dict)
    time_per_step_s: float = 0.0
    extra_renders: int = 0  # renders beyond one per period (scanning)

    def summary(self) -> dict:
        return {**self.metrics, "n_collisions": len(self.collisions), "steps": len(self.v),
                "time_per_step_s": self.time_per_step_s, "extra_renders": self.extra_renders}

    def arrays(self) -> dict:
        return {k: getattr(self, k) for k in
                ("t", "x", "y", "theta", "v", "omega", "d_left", "d_right")}


def novelties(model, views: np.ndarray) -> np.ndarray:
    """``model.novelty(views)`` as a numpy array (B,): a torch tensor is detached and copied."""
    d = model.novelty(views)
    return d.detach().cpu().numpy() if hasattr(d, "detach") else np.asarray(d)


def _novelty(model, left: np.ndarray, right: np.ndarray) -> tuple[float, float]:
    d = novelties(model, np.stack([left, right]))
    return float(d[0]), float(d[1])


def place_start(sim, training: Training, noise: Noise, rng) -> None:
    """``sim.reset`` at the route's start, moved by the start noise drawn from ``rng`` (a draw
    that lands in furniture is redrawn, up to 100 times); the trial loop and mbnav.env share it."""
    x, y, th = training.start
    if noise.start_pose > 0 or noise.start_heading > 0:
        for _ in range(100):  # redraw starts that land in furniture
            dx, dy = rng.normal(0.0, noise.start_pose, size=2)
            if sim.world.is_free(x + dx, y + dy, sim.robot.base_radius):
                break
        else:
            raise fail("noise.start_pose", noise.start_pose, "small enough that a start pose "
                       f"drawn around {training.start[:2]} lands on free floor (none of 100 did)")
        x, y, th = x + dx, y + dy, th + rng.normal(0.0, noise.start_heading)
    sim.reset(x, y, th)


def noisy_render(sim, noise: Noise, rng) -> np.ndarray:
    """``sim.render()`` plus the image noise drawn from ``rng``, clipped to [0, 255] uint8."""
    rgb = sim.render()
    if noise.image > 0:
        rgb = np.clip(rgb + rng.normal(0.0, noise.image, rgb.shape), 0, 255).astype(np.uint8)
    return rgb


def motor_noise(noise: Noise, rng) -> float:
    """One period's ω noise (rad/s) drawn from ``rng``; 0.0 and no draw when σ_motor is 0."""
    return rng.normal(0.0, noise.motor) if noise.motor > 0 else 0.0


def steering_policy(steering: Steering | None, alpha: float | None) -> Steering:
    """The policy a trial steers by: ``steering``, or ``LateralSteering(alpha)``; one of them."""
    if (steering is None) == (alpha is None):
        raise fail("steering", steering, "a steering policy (mbnav.nav.steering.Steering), or "
                   f"None with alpha (the lateral law's gain) set; not both (alpha={alpha})")
    if steering is None:
        return LateralSteering(alpha)
    if not isinstance(steering, Steering):
        raise fail("steering", type(steering).__name__, "a steering policy with reset(), "
                   "omega(k, d_left, d_right, sim, model, vision) and extra_renders "
                   "(mbnav.nav.steering.Steering)")
    return steering


def run_trial(sim, model, training: Training, *, vision: Vision, v_test: float,
              alpha: float | None = None, steering: Steering | None = None,
              duration: float | None = None, success_radius: float = 2.0, noise: Noise = Noise(),
              rng: np.random.Generator | None = None, learn: bool = True) -> TrialResult:
    """Run one closed-loop test of ``model`` on ``training``'s route, steered by ``steering``
    (or the lateral law at gain ``alpha``); see the module docstring."""
    v_test = fence("trial.v_test", v_test, "v_test")
    steering = steering_policy(steering, alpha)
    success_radius = fence("trial.success_radius", success_radius, "success_radius")
    duration = training.length / v_test if duration is None else duration
    n = int(round(fence("trial.duration", duration, "duration") / sim.control_dt))
    if n < 1:
        raise fail("duration", duration, f">= control_dt={sim.control_dt} (one control period)")
    rng = np.random.default_rng(0) if rng is None else rng
    _noise.check_neural(noise, model)
    _noise.check_camera_height(noise, sim.camera.height)
    if learn:
        teach(model, training, sim, vision)
    steering.reset()
    extra = _noise.stream(noise, rng)   # the wheel and neural noise's child generator, or None
    brain = _noise.wrap(model, noise, extra)   # the model, or it under the neural noise
    place_start(sim, training, noise, rng)
    poses = np.empty((n + 1, 3))
    cmds = np.empty((n, 4))  # v, ω, d_L, d_R
    hits = []
    poses[0] = sim.pose()
    t0 = time.perf_counter()
    with _noise.camera_for_test(sim, noise):
        for k in range(n):
            f = vision.fields(noisy_render(sim, noise, rng))
            dl, dr = _novelty(brain, f["left"], f["right"])
            w = steering.omega(k, dl, dr, sim, brain, vision)
            w += motor_noise(noise, rng)
            gain, offset = _noise.wheel_perturbation(noise, extra)
            hits += [((k + 1) * sim.control_dt, h)
                     for h in sim.step(v_test, w, wheel_gain=gain, wheel_offset=offset)]
            cmds[k] = (v_test, w, dl, dr)
            poses[k + 1] = sim.pose()
    elapsed = time.perf_counter() - t0
    res = TrialResult(np.arange(n + 1) * sim.control_dt, poses[:, 0], poses[:, 1], poses[:, 2],
                      cmds[:, 0], cmds[:, 1], cmds[:, 2], cmds[:, 3], hits,
                      time_per_step_s=elapsed / max(n, 1), extra_renders=steering.extra_renders)
    res.metrics = path_metrics(poses[:, :2], training.path[:, 1:3], training.end, success_radius)
    return res
