"""``Simulation``: one PyBullet client holding a world, the robot and its camera.

Each control period (``control_dt``, default 0.1 s) :meth:`Simulation.step` sets the two wheel
velocity motors from (v, ω) and runs ``control_dt / physics_dt`` physics steps (default 12 of
1/120 s, the rate of iGibson's simulator).
Any contact between the robot and a body other than the floor is a collision; ``step`` returns the
names of bodies newly in contact. The client is ``p.DIRECT`` unless ``gui=True``; every PyBullet
call names its client, so many simulations can live in one process. No ``resetSimulation`` (it
leaks): :meth:`reset` teleports the robot.

>>> with Simulation(0) as sim:
...     sim.reset(-0.2, 0.9, 3.14159)
...     hits = sim.step(0.3, 0.0)         # names of bodies newly touched
...     img = sim.render()
>>> hits, img.shape, img.dtype
([], (48, 48, 3), dtype('uint8'))
"""

from __future__ import annotations

import hashlib
import json
import math

import pybullet as p

from mbnav import DEFAULT_WORLD
from mbnav.config import check_finite, fail, fence, invalid
from mbnav.sim.build import build, touched
from mbnav.sim.camera import LIGHT, LIGHT_DIRECTION, Camera
from mbnav.sim.robot import Robot
from mbnav.sim.world import World
from mbnav.sim.worlds import make_world

# 12 physics steps of 1/120 s per control period with 15 constraint-solver iterations (PyBullet's
# default is 50) keep (v, ω) within ~4% of the command on a flat floor (tests/sim/test_sim_robot.py;
# 24 steps of 1/240 s with 10 iterations: ~3%) at 0.55x the physics time. 1/120 s with 10
# iterations loosens the tracking to ~7%, 1/60 s to ~24%. Measured in benchmarks/bench_physics.py.
SOLVER_ITERATIONS = 15
# Two orthogonal friction directions per contact (Bullet's pyramid approximation) instead of the
# friction cone: about 15% less physics time per step, and (v, ω) is still tracked within ~2%
# (tests/sim/test_sim_robot.py). Measured in benchmarks/bench_step.py.
CONE_FRICTION = False
LIGHT_AMBIENT = LIGHT["lightAmbientCoeff"]


class Simulation:
    def __init__(self, world_seed: int = 0, *, world: str = DEFAULT_WORLD, render_size: int = 48,
                 fov_deg: float = 90.0, camera_height: float = 0.6, physics_dt: float = 1 / 120,
                 control_dt: float = 0.1, wheel_radius: float = 0.0613, axle_track: float = 0.372,
                 base_radius: float = 0.28, gui: bool = False, world_options: dict | None = None,
                 texture_dir=None):
        for key, val in (("physics.physics_dt", physics_dt), ("physics.control_dt", control_dt),
                         ("robot.wheel_radius", wheel_radius), ("robot.axle_track", axle_track),
                         ("robot.base_radius", base_radius)):
            fence(key, val, key.split(".")[1])       # the values are kept as given (cache keys)
        n_sub = control_dt / physics_dt
        if abs(n_sub - round(n_sub)) > 1e-6 or round(n_sub) < 1:
            raise fail("control_dt", control_dt, "a positive integer multiple of "
                       f"physics_dt={physics_dt}", as_typed=True)
        self.n_substeps = int(round(n_sub))
        self.world_seed, self.world_name = int(world_seed), world
        self.physics_dt, self.control_dt = physics_dt, control_dt
        self.world_options = {k: v for k, v in (world_options or {}).items() if v is not None}
        self.world: World = make_world(world, world_seed, **self.world_options)
        self.client = p.connect(p.GUI if gui else p.DIRECT)
        try:
            self.camera = Camera(self.client, render_size, fov_deg, camera_height)
            p.setGravity(0, 0, -9.81, physicsClientId=self.client)
            # one stepSimulation call = one control period of n_substeps physics steps of
            # physics_dt (bit-identical to n_substeps calls, minus the Python call overhead)
            p.setPhysicsEngineParameter(fixedTimeStep=control_dt, numSubSteps=self.n_substeps,
                                        numSolverIterations=SOLVER_ITERATIONS,
                                        enableConeFriction=int(CONE_FRICTION),
                                        physicsClientId=self.client)
            self.floor_id, self.names = build(self.client, self.world, texture_dir=texture_dir)
            self.robot = Robot(self.client, wheel_radius, axle_track, base_radius, visual=gui)
        except Exception:
            p.disconnect(self.client)
            raise
        self._contacts: set[str] = set()
        self._planes_x = self._planes_y = None  # face planes, for _safe_heading
        self.time = 0.0

    # ---- configuration -------------------------------------------------------------------------
    def settings(self) -> dict:
        """Everything that changes a rendered image or a trajectory (used in cache keys).

        ``version`` 2: pyramid friction became the default (training paths changed with it);
        3: 1/120 s physics steps with 15 solver iterations.

        ``world_digest`` hashes the world's geometry and colours, so editing the layout of a
        world invalidates cached training views even under the same name and seed.

        A camera changed for a test (:meth:`Camera.changed`) shows here: its height as
        ``camera_height``, and a light other than the default as ``light_direction`` and
        ``ambient`` (absent at the default, so today's keys stay as they were)."""
        r, cam = self.robot, self.camera
        digest = hashlib.sha256(json.dumps(self.world.to_dict(), sort_keys=True).encode())
        light = {} if (cam.light_direction, cam.ambient) == (LIGHT_DIRECTION, LIGHT_AMBIENT) \
            else {"light_direction": list(cam.light_direction), "ambient": cam.ambient}
        return {**light, "world": self.world_name, "world_seed": self.world_seed,
                "world_digest": digest.hexdigest()[:16],
                "render_size": self.camera.size, "fov_deg": self.camera.fov_deg,
                "camera_height": self.camera.height, "physics_dt": self.physics_dt,
                "control_dt": self.control_dt, "wheel_radius": r.wheel_radius,
                "axle_track": r.axle_track, "base_radius": r.base_radius,
                "solver_iterations": SOLVER_ITERATIONS, "cone_friction": CONE_FRICTION,
                "version": 3}

    # ---- motion --------------------------------------------------------------------------------
    def reset(self, x: float, y: float, theta: float) -> None:
        """Put the robot at rest at (x, y, θ); ValueError if its footprint is not free."""
        x, y, theta = (check_finite(n, v) for n, v in (("x", x), ("y", y), ("theta", theta)))
        rad = self.robot.base_radius
        if not self.world.inside(x, y, rad):
            raise invalid("start pose", f"({x:.3f}, {y:.3f})", f"the robot (radius {rad}) must "
                          f"lie inside the world bounds {self.world.bounds}", as_typed=True)
        hit = self.world.blocking(x, y, rad)
        if hit:
            raise invalid("start pose", f"({x:.3f}, {y:.3f})", f"the robot (radius {rad}) "
                          f"overlaps {', '.join(hit)}; must be on free floor", as_typed=True)
        self.robot.place(x, y, theta)
        self._contacts = set()
        self.time = 0.0

    def step(self, v: float, omega: float, *, wheel_gain: tuple[float, float] | None = None,
             wheel_offset: tuple[float, float] | None = None) -> list[str]:
        """One control period at (v m/s, ω rad/s CCW+); returns names of bodies newly touched.

        ``wheel_gain`` (factors) and ``wheel_offset`` (rad/s), (left, right), perturb the
        wheels' speeds for this period: ``u·gain + offset`` (:meth:`Robot.command`)."""
        self.robot.command(v, omega, wheel_gain, wheel_offset)
        p.stepSimulation(physicsClientId=self.client)
        self.time += self.control_dt
        now = self.contacts()
        new = sorted(now - self._contacts)
        self._contacts = now
        return new

    def contacts(self) -> set[str]:
        """Names of bodies other than the floor that the robot touches now."""
        pts = p.getContactPoints(bodyA=self.robot.id, physicsClientId=self.client)
        out = set()
        for c in pts:
            if c[2] == self.floor_id:
                continue
            name = self.names.get(c[2], str(c[2]))
            out.add(name if isinstance(name, str) else touched(name, c[6]))  # compound: its box
        return out

    def pose(self) -> tuple[float, float, float]:
        return self.robot.pose()

    def velocity(self) -> tuple[float, float]:
        """(forward speed m/s, yaw rate rad/s) of the base now."""
        lin, ang = p.getBaseVelocity(self.robot.id, physicsClientId=self.client)
        th = self.pose()[2]
        return lin[0] * math.cos(th) + lin[1] * math.sin(th), ang[2]

    # ---- vision --------------------------------------------------------------------------------
    def render(self):
        """(render_size, render_size, 3) uint8 RGB image from the robot's camera."""
        return self.render_at(*self.pose())

    def render_at(self, x: float, y: float, theta: float):
        """Camera image at a pose without moving the robot (the robot itself is invisible)."""
        return self.camera.render(x, y, self._safe_heading(x, y, theta))

    def _safe_heading(self, x: float, y: float, theta: float) -> float:
        """``theta``, turned by 1e-5 rad where TinyRenderer would never return.

        It hangs when the eye lies exactly in the plane of a box face that is perpendicular to
        the view direction (e.g. the paper route's start, y = -0.2 on the dining table's south
        face, looking exactly north): the face's vertices all project to infinity. That needs a
        heading within 1e-7 rad of a multiple of 90 degrees and the eye within 1e-9 m of a face
        plane; any other pose is rendered as given."""
        k = round(theta / (math.pi / 2))
        if abs(theta - k * math.pi / 2) > 1e-7:
            return theta
        planes = self._planes_x if k % 2 == 0 else self._planes_y
        eye = x if k % 2 == 0 else y
        if planes is None:
            boxes = self.world.obstacles + self.world.decor
            self._planes_x = {c for b in boxes for c in (b.xmin, b.xmax)}
            self._planes_y = {c for b in boxes for c in (b.ymin, b.ymax)}
            planes = self._planes_x if k % 2 == 0 else self._planes_y
        return theta + 1e-5 if any(abs(eye - c) < 1e-9 for c in planes) else theta

    # ---- lifetime ------------------------------------------------------------------------------
    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass
