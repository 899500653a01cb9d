"""A Freight-like differential-drive base: URDF text, loading, wheel motors.

The base is a cylinder of radius ``base_radius`` (0.28 m) and 0.30 m height standing 0.03 m above
the floor, 70 kg. Two driven wheels of radius ``wheel_radius``
(0.0613 m) sit ``axle_track`` (0.372 m) apart on the y axis of the base; two low-friction spherical
casters at the front and back keep it level. Differential drive (ω counter-clockwise positive):

    u_left  = (v - ω·L/2) / r,      u_right = (v + ω·L/2) / r      [rad/s]

set as ``VELOCITY_CONTROL`` targets each control period (perturbed, if asked, as
``u·gain + offset`` per wheel: the trials' wheel noise, mbnav.nav.noise). Contact geometry
decides how well the command is tracked:

* each wheel collides as a sphere of the wheel's radius, so it touches the floor at one point on its
  mid-plane (a cylinder touches at either rim, which changes the effective track by ±10%);
* wheels have μ = 1 with a friction anchor and no spinning or rolling friction;
* the casters are frictionless spheres on the base link hanging 2 mm above the floor, and the
  centre of mass sits 2 cm ahead of the axle, so the wheels carry the weight and the base leans
  on its front caster.

``mbnav/assets/freight.urdf`` is :func:`urdf_text` at the default sizes with visuals (for use
outside this package); the simulation writes its own copy for the sizes it is given. Measured on a
flat floor, (v, ω) is tracked within ~5% (tests/sim/test_sim_robot.py). The pose is the axle centre
(PyBullet reports the centre of mass; :meth:`Robot.pose` corrects for the offset).
"""

from __future__ import annotations

import hashlib
import math
import tempfile
from pathlib import Path

import pybullet as p

from mbnav.io import atomic_write_bytes

BASE_HEIGHT = 0.30
BASE_CLEARANCE = 0.03
MASS = 70.0
CASTER_RADIUS = 0.03
CASTER_GAP = 0.002  # casters hang 2 mm above the floor, so the wheels carry the weight
COM_X = 0.02  # centre of mass 2 cm ahead of the axle: the base leans on its front caster
COM_HEIGHT = BASE_CLEARANCE + BASE_HEIGHT / 2

_URDF = """<?xml version="1.0"?>
<robot name="freight_like">
  <link name="base_link">
    <inertial><origin xyz="{com_x} 0 {zc}"/><mass value="{mass}"/>
      <inertia ixx="{ixx}" iyy="{ixx}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 {zc}"/>
      <geometry><cylinder radius="{R}" length="{H}"/></geometry></collision>
    <collision><origin xyz="{cx} 0 {cz}"/><geometry><sphere radius="{cr}"/></geometry></collision>
    <collision><origin xyz="-{cx} 0 {cz}"/><geometry><sphere radius="{cr}"/></geometry></collision>
    {base_visual}
  </link>
{wheels}
</robot>
"""

_WHEEL = """  <link name="{name}">
    <inertial><mass value="1.5"/>
      <inertia ixx="0.0016" iyy="0.0028" izz="0.0016" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="{r}"/></geometry></collision>
    {visual}
  </link>
  <joint name="{name}_joint" type="continuous">
    <parent link="base_link"/><child link="{name}"/>
    <origin xyz="0 {y} {r}"/><axis xyz="0 1 0"/>
  </joint>"""

# Without a visual shape PyBullet would draw the collision shapes; this speck hides in the base.
_HIDDEN = '<visual><geometry><sphere radius="0.0001"/></geometry></visual>'


def urdf_text(wheel_radius: float = 0.0613, axle_track: float = 0.372, base_radius: float = 0.28,
              visual: bool = True) -> str:
    """The robot's URDF. ``visual=False`` omits visual shapes so the camera never sees the robot."""
    R, H = base_radius, BASE_HEIGHT
    zc = BASE_CLEARANCE + H / 2
    vis = (lambda g, o="": f'<visual>{o}<geometry>{g}</geometry>'
           f'<material name="m"><color rgba="0.3 0.3 0.35 1"/></material></visual>') if visual \
        else (lambda g, o="": _HIDDEN)
    base_vis = vis(f'<cylinder radius="{R}" length="{H}"/>', f'<origin xyz="0 0 {zc}"/>')
    wheels = "\n".join(
        _WHEEL.format(name=n, r=wheel_radius, y=s * axle_track / 2,
                      visual=vis(f'<cylinder radius="{wheel_radius}" length="0.04"/>',
                                 '<origin rpy="1.5708 0 0"/>'))
        for n, s in (("wheel_left", 1), ("wheel_right", -1)))
    cx = base_radius - CASTER_RADIUS - 0.02
    ixx = MASS * (3 * R**2 + H**2) / 12
    izz = MASS * R**2 / 2
    return _URDF.format(zc=zc, mass=MASS, ixx=ixx, izz=izz, R=R, H=H, base_visual=base_vis,
                        wheels=wheels, cx=cx, cr=CASTER_RADIUS,
                        cz=CASTER_RADIUS + CASTER_GAP, com_x=COM_X)


def urdf_path(**kwargs) -> str:
    """Write :func:`urdf_text` to a content-addressed temp file (atomically); return its path."""
    text = urdf_text(**kwargs)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / "mbnav_urdf"
    folder.mkdir(exist_ok=True)
    path = folder / f"freight_{digest}.urdf"
    if not path.exists():
        atomic_write_bytes(path, text.encode())
    return str(path)


class Robot:
    """The loaded base in one PyBullet client; drives its wheels and reads its pose."""

    def __init__(self, client: int, wheel_radius: float, axle_track: float, base_radius: float,
                 visual: bool = False, max_force: float = 1000.0):
        self.client = client
        self.wheel_radius = wheel_radius
        self.axle_track = axle_track
        self.base_radius = base_radius
        self.max_force = max_force
        path = urdf_path(wheel_radius=wheel_radius, axle_track=axle_track,
                         base_radius=base_radius, visual=visual)
        self.id = p.loadURDF(path, [0, 0, 0], flags=p.URDF_USE_IMPLICIT_CYLINDER,
                             physicsClientId=client)
        names = {p.getJointInfo(self.id, j, physicsClientId=client)[1].decode(): j
                 for j in range(p.getNumJoints(self.id, physicsClientId=client))}
        self.left, self.right = names["wheel_left_joint"], names["wheel_right_joint"]
        for j in (self.left, self.right):
            p.changeDynamics(self.id, j, lateralFriction=1.0, spinningFriction=0.0,
                             rollingFriction=0.0, frictionAnchor=1, physicsClientId=client)
        # The base link holds the body cylinder and both caster spheres: frictionless.
        p.changeDynamics(self.id, -1, lateralFriction=0.0, spinningFriction=0.0,
                         rollingFriction=0.0, physicsClientId=client)

    def wheel_speeds(self, v: float, omega: float) -> tuple[float, float]:
        """(u_left, u_right) in rad/s for linear speed v (m/s) and yaw rate omega (rad/s, CCW+)."""
        half = omega * self.axle_track / 2
        return (v - half) / self.wheel_radius, (v + half) / self.wheel_radius

    def command(self, v: float, omega: float, gain: tuple[float, float] | None = None,
                offset: tuple[float, float] | None = None) -> None:
        """Set the wheel motors for (v, ω): ``u·gain + offset`` per wheel (left, right), where
        ``gain`` (factors) and ``offset`` (rad/s) are given; None leaves the speeds as they are."""
        ul, ur = self.wheel_speeds(v, omega)
        if gain is not None:
            ul, ur = ul * gain[0], ur * gain[1]
        if offset is not None:
            ul, ur = ul + offset[0], ur + offset[1]
        p.setJointMotorControlArray(self.id, [self.left, self.right], p.VELOCITY_CONTROL,
                                    targetVelocities=[ul, ur],
                                    forces=[self.max_force, self.max_force],
                                    physicsClientId=self.client)

    def place(self, x: float, y: float, theta: float) -> None:
        """Teleport the base to (x, y, θ) at rest, wheels stopped."""
        q = p.getQuaternionFromEuler([0, 0, theta])
        # PyBullet places the base's centre of mass, which sits COM_HEIGHT above the link origin.
        c, s = math.cos(theta), math.sin(theta)
        p.resetBasePositionAndOrientation(self.id, [x + COM_X * c, y + COM_X * s, COM_HEIGHT], q,
                                          physicsClientId=self.client)
        p.resetBaseVelocity(self.id, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        for j in (self.left, self.right):
            p.resetJointState(self.id, j, 0.0, 0.0, physicsClientId=self.client)
        self.command(0.0, 0.0)

    def pose(self) -> tuple[float, float, float]:
        pos, q = p.getBasePositionAndOrientation(self.id, physicsClientId=self.client)
        yaw = p.getEulerFromQuaternion(q)[2]
        # the reported position is the centre of mass; the pose is the axle centre
        return (float(pos[0] - COM_X * math.cos(yaw)), float(pos[1] - COM_X * math.sin(yaw)),
                float(yaw))
