"""The Jaco throwing a tennis ball at the ring-throw box, in MuJoCo.

What is composed, and where it comes from
-----------------------------------------
Built at run time with ``mujoco.MjSpec`` around dm_control's Kinova models, read from
the installed package (:func:`neurocoach.world.assets.jaco_arm_xml`; nothing copied):

* the arm (``jaco_arm.xml``) with the three-finger hand (``jaco_hand.xml``) attached
  at the arm's ``wristsite``, as dm_control's composer attaches it; the base raised
  onto the thrower's vertical (:func:`neurocoach.robot.jaco.default_robot`). The arm is
  driven kinematically (its joint positions and velocities are set, a perfectly
  tracking position controller, with no torque or joint-speed limits); its geoms do
  not collide (a kinematic arm needs no contacts, and the ball, carried at the grip
  point between the fingers, leaves through them);
* the ball: a free sphere with the ring-throw world's tennis ball radius, mass and
  drag (:data:`neurocoach.world.ring_throw.DEFAULT_GEOMETRY`), flying under MuJoCo's
  gravity and MuJoCo's *ellipsoid fluid model* with ``density`` = the world's air
  density, ``viscosity`` 0 and blunt-drag coefficient ``C_d / 2``: the model's drag is
  ``C_blunt rho A |v| v`` (no 1/2), so this is exactly the ring-throw world's
  ``(rho C_d A / 2) |v| v`` (checked on ``qfrc_fluid`` in the tests). Slender drag
  does not act on a sphere; angular drag is kept; Kutta and Magnus lift are 0 (the
  ring-throw world has no spin and the ball leaves without any);
* the box: a mocap body (moved per throw without recompiling) at the ring centre,
  tilted with the opening's normal (:func:`neurocoach.world.ring_throw.opening_normal`):
  a square top plate with a circular opening, four walls and a floor. MuJoCo has no
  holes, so the plate is ``N_RING_SEGMENTS`` convex prisms (meshes) that tile the
  square minus a regular polygon whose inscribed circle is the opening. They do not
  overlap: a first version built from overlapping boxes pushed a ball resting on the
  plate sideways at the boxes' inner edges (it rolled into the hole from 2 cm outside
  the rim). Box sizes are ours (the seed gives none): 0.40 m square, 0.30 m deep,
  2 cm plate and walls (thick enough that a ball moving 1 cm per step cannot pass
  through before its contact pushes it back);
* the room floor, a plane at z = 0.

Contacts take the defaults the Jaco model brings (dm_control's ``common.xml``, which
the arm's file includes: ``solimp`` (0.99, 0.999, 0.001), sliding friction 1,
``nativeccd`` off), except that the ball (``priority`` 1, so its values rule its
contacts) has ``solref`` (0.004 s, 1), twice the step, instead of the model's
(0.01 s, 1): with 0.01 s a ball falling onto the plate at 2 m/s sank 5.6 mm, touched
the neighbouring pieces' top edges, whose contact normals lean outward, and rolled
(dropped 13 cm from the centre, it came to rest at 18 cm); with 0.004 s it stays
where it falls. Both are critically damped: the ball does not bounce. A tennis ball
does (ITF rebound test: 135-147 cm from a 254 cm drop), but a
4-5 ms impact cannot be resolved at a 2 ms step: with a contact time constant of 4-5 ms
and damping ratio 0.1-0.15, our 254 cm drop test rebounded to 1.7-8.4 m, mostly above
its drop height (energy gained). So rim hits end with the ball rolling in or off, not
bouncing, which is a limitation.

The throw
---------
The ball is carried at the hand's ``gripsite`` (its state set to the site's pose and
velocity at every step) while the arm sweeps the last ``windup_s`` of its swing at the
planned joint velocity, and released at the planned posture: from then on MuJoCo alone
moves it. The arm then holds still (gravity compensated). MuJoCo decides the outcome:

* ``success``: the ball centre is inside the box, below the top plate, and near the
  box floor or at rest (with no bounce it cannot leave again);
* ``miss_radial_m``: the horizontal distance from the ring centre where the ball centre
  first descends through the ring-centre height (seed 000's precision measure, as in
  :mod:`neurocoach.world.ring_throw`), located on the step's cubic Hermite path; a
  ball that comes to rest on the box top (above that height) is measured where it
  lies, as the seed measures "the current location of the ball";
* ``crossing_point_m`` and whether a contact happened before it
  (``contact_before_crossing``); ``landing_point_m``: the ball centre at its first
  contact with anything.

A flight ends when the ball is in the box, on the room floor, at rest on the box, or
after ``max_flight_s``. Integration: RK4 at 2 ms. Measured on 97 free flights against
the ring-throw solver at its former 5 ms step: RK4 lands within 1e-11 m; semi-implicit
Euler and implicitfast at 2 ms within 9.3 mm and 8.3 mm (mean about 5 mm), too close to
the 1 cm tolerance. (The solver's step is 20 ms since, itself within 2.4 nm of DOP853:
``benchmarks/bench_ring_throw.py``.)
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import mujoco
import numpy as np

from neurocoach._validate import InputError, check_float
from neurocoach.robot.jaco import HOME_Q, N_JOINTS, Jaco, default_robot
from neurocoach.world.assets import jaco_arm_xml
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    RingConfiguration,
    RingThrowGeometry,
    ring_centre_m,
)

logger = logging.getLogger(__name__)

__all__ = [
    "BOX_HALF_WIDTH_M",
    "BOX_DEPTH_M",
    "PLATE_THICKNESS_M",
    "WALL_THICKNESS_M",
    "N_RING_SEGMENTS",
    "END_EFFECTOR_SITE",
    "MujocoThrowOutcome",
    "JacoThrowScene",
    "box_quaternion",
]

#: Half the side of the box's square top (m).
BOX_HALF_WIDTH_M: float = 0.20
#: Depth of the box below its top (m).
BOX_DEPTH_M: float = 0.30
#: Thickness of the top plate (m); its mid-plane is the opening plane.
PLATE_THICKNESS_M: float = 0.02
#: Thickness of the walls and floor (m).
WALL_THICKNESS_M: float = 0.02
#: Convex pieces that make the top plate around the opening.
N_RING_SEGMENTS: int = 32
#: The end-effector site: the hand's grip point (see :mod:`neurocoach.robot.jaco`).
END_EFFECTOR_SITE: str = "hand/gripsite"

_BALL_BIT = 4  # collision bits: the ball and the box/floor see each other only
_TIMESTEP_S = 0.002
# The ball's contact time constant (s): twice the step, the stiffest MuJoCo keeps stable.
_BALL_SOLREF_TIMECONST_S = 2 * _TIMESTEP_S
# Velocity change (m/s) in one step beyond gravity and drag that counts as a contact;
# the first-order prediction is off by about 1e-6 m/s in free flight.
_CONTACT_DV_MPS = 1e-3


def box_quaternion(tilt_rad: float, pan_rad: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of the box: yaw by pan, then pitch the top away by tilt.

    The box's local +z becomes :func:`~neurocoach.world.ring_throw.opening_normal`.
    """
    qz = np.array([np.cos(pan_rad / 2), 0.0, 0.0, np.sin(pan_rad / 2)])
    qy = np.array([np.cos(tilt_rad / 2), 0.0, np.sin(tilt_rad / 2), 0.0])
    out = np.empty(4)
    mujoco.mju_mulQuat(out, qz, qy)
    return out


@dataclass(frozen=True)
class MujocoThrowOutcome:
    """What MuJoCo made of a batch of throws (n throws).

    Parameters
    ----------
    success : ndarray of bool, shape (n,)
        The ball ended inside the box.
    miss_radial_m : ndarray of shape (n,)
        Horizontal distance (m) from the ring centre where the ball centre first
        descended through the ring-centre height; for a ball that stopped on the box
        top without doing so, where it lies; ``inf`` otherwise.
    crossing_point_m : ndarray of shape (n, 3)
        That crossing (m); ``nan`` rows when none.
    contact_before_crossing : ndarray of bool, shape (n,)
        The ball touched something before that crossing.
    landing_point_m : ndarray of shape (n, 3)
        Ball centre at its first contact (m); ``nan`` rows when none.
    release_position_m, release_velocity_mps : ndarray of shape (n, 3)
        The ball's state at release as MuJoCo computed it (m, m/s).
    flight_time_s : ndarray of shape (n,)
        Simulated time after release (s).
    """

    success: np.ndarray
    miss_radial_m: np.ndarray
    crossing_point_m: np.ndarray
    contact_before_crossing: np.ndarray
    landing_point_m: np.ndarray
    release_position_m: np.ndarray
    release_velocity_mps: np.ndarray
    flight_time_s: np.ndarray

    def within(self, radius_m: float) -> np.ndarray:
        """Return ``miss_radial_m <= radius_m``, shape (n,) bool."""
        return self.miss_radial_m <= radius_m


def _add_box(spec: mujoco.MjSpec, geometry: RingThrowGeometry) -> None:
    body = spec.worldbody.add_body(name="box", mocap=True, pos=[10.0, 0.0, 0.6])
    rgba = [0.55, 0.35, 0.2, 1.0]

    def geom(name, size, pos, quat=(1.0, 0.0, 0.0, 0.0)):
        body.add_geom(name=f"box_{name}", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(size),
                      pos=list(pos), quat=list(quat), rgba=rgba,
                      contype=_BALL_BIT, conaffinity=0, condim=3)

    R, L = geometry.opening_radius_m, BOX_HALF_WIDTH_M
    h = PLATE_THICKNESS_M / 2
    for k, outline in enumerate(_plate_wedges(R, L, N_RING_SEGMENTS)):
        verts = np.concatenate([np.c_[outline, np.full(len(outline), -h)],
                                np.c_[outline, np.full(len(outline), h)]])
        spec.add_mesh(name=f"box_wedge_{k}", uservert=verts.ravel().tolist())
        body.add_geom(name=f"box_top_{k}", type=mujoco.mjtGeom.mjGEOM_MESH,
                      meshname=f"box_wedge_{k}", rgba=rgba, contype=_BALL_BIT,
                      conaffinity=0, condim=3)
    t = WALL_THICKNESS_M / 2
    depth = BOX_DEPTH_M / 2
    geom("wall_px", (t, L, depth), (L - t, 0.0, -depth))
    geom("wall_nx", (t, L, depth), (-L + t, 0.0, -depth))
    geom("wall_py", (L, t, depth), (0.0, L - t, -depth))
    geom("wall_ny", (L, t, depth), (0.0, -L + t, -depth))
    geom("floor", (L, L, t), (0.0, 0.0, -BOX_DEPTH_M + t))


def _hermite_crossing(p0, v0, p1, v1, dt, height):
    """Point (3,) where the step's cubic Hermite path (ends p, v) descends through ``height``.

    Linear interpolation would misplace a crossing near the top of a flight by up to a
    step's horizontal travel (about 8 mm); the cubic is exact for a parabola.
    """
    def path(tau):
        t2, t3 = tau * tau, tau * tau * tau
        pos = ((2 * t3 - 3 * t2 + 1) * p0 + (t3 - 2 * t2 + tau) * dt * v0
               + (-2 * t3 + 3 * t2) * p1 + (t3 - t2) * dt * v1)
        vel = ((6 * t2 - 6 * tau) * p0 / dt + (3 * t2 - 4 * tau + 1) * v0
               + (-6 * t2 + 6 * tau) * p1 / dt + (3 * t2 - 2 * tau) * v1)
        return pos, vel

    tau = (p0[2] - height) / (p0[2] - p1[2])
    for _ in range(8):
        pos, vel = path(tau)
        if vel[2] == 0.0:
            break
        tau = min(1.0, max(0.0, tau - (pos[2] - height) / (vel[2] * dt)))
    pos, _ = path(tau)
    pos[2] = height
    return pos


def _plate_wedges(radius_m: float, half_width_m: float, n: int) -> list[np.ndarray]:
    """Outlines (k, 2) of ``n`` convex pieces that tile a square minus a regular polygon.

    The square has half-side ``half_width_m``; the polygon has ``n`` sides and inradius
    ``radius_m`` (it contains the opening's circle, its corners 1/cos(pi/n) further
    out). Piece ``k`` lies between the rays at ``(2k -+ 1) pi / n``; a square corner
    inside that angle is one of its vertices. The pieces do not overlap, so a ball
    rolling on the plate meets no inner edges that would push it sideways.
    """
    corner_r = radius_m / np.cos(np.pi / n)

    def on_square(angle):
        c, s = np.cos(angle), np.sin(angle)
        return half_width_m / max(abs(c), abs(s)) * np.array([c, s])

    corners = [np.pi / 4 + j * np.pi / 2 for j in range(4)]
    out = []
    for k in range(n):
        a0, a1 = (2 * k - 1) * np.pi / n, (2 * k + 1) * np.pi / n
        inner = [corner_r * np.array([np.cos(a0), np.sin(a0)]),
                 corner_r * np.array([np.cos(a1), np.sin(a1)])]
        outer = [on_square(a1)]
        for c in corners:
            for shift in (0.0, 2 * np.pi, -2 * np.pi):
                if a0 < c + shift < a1:
                    outer.append(on_square(c + shift))
        outer.append(on_square(a0))
        out.append(np.array(inner + outer))
    return out


def build_spec(
    geometry: RingThrowGeometry = DEFAULT_GEOMETRY,
    robot: Jaco | None = None,
) -> mujoco.MjSpec:
    """Compose the scene's ``MjSpec`` (arm, hand, ball, box, floor); see the module notes."""
    robot = robot or default_robot()
    arm_path = jaco_arm_xml()
    spec = mujoco.MjSpec.from_file(str(arm_path))
    hand = mujoco.MjSpec.from_file(str(arm_path.parent / "jaco_hand.xml"))
    spec.site("wristsite").attach_body(hand.body("hand"), "hand/", "")
    spec.body("b_base").pos = list(robot.base_position_m)
    for g in spec.geoms:
        g.contype = 0
        g.conaffinity = 0
    for b in spec.bodies:
        if b.name != "world":
            b.gravcomp = 1.0
    for j in spec.joints:  # kinematic arm: joint friction would only cost constraint rows
        j.frictionloss = 0.0
    spec.option.timestep = _TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.gravity = [0.0, 0.0, -geometry.gravity_mps2]
    spec.option.density = geometry.air_density_kgpm3
    spec.option.viscosity = 0.0
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE,
                            size=[5.0, 5.0, 0.1], contype=_BALL_BIT, conaffinity=0)
    ball = spec.worldbody.add_body(name="ball", pos=[0.0, 0.0, 2.0])
    ball.add_freejoint(name="ball")
    ball.add_geom(
        name="ball", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[geometry.ball_radius_m, 0, 0],
        mass=geometry.ball_mass_kg, rgba=[0.8, 0.9, 0.2, 1.0],
        contype=_BALL_BIT, conaffinity=_BALL_BIT, condim=3,
        priority=1, solref=[_BALL_SOLREF_TIMECONST_S, 1.0],
        fluid_ellipsoid=1,
        fluid_coefs=[geometry.drag_coefficient / 2, 0.25, 1.5, 0.0, 0.0],
    )
    _add_box(spec, geometry)
    return spec


class JacoThrowScene:
    """The compiled scene and its data; throws one ball at a time.

    Parameters
    ----------
    geometry : RingThrowGeometry, default DEFAULT_GEOMETRY
        Ball, opening and air (the ring-throw world's).
    robot : Jaco, optional
        Base placement; default as :func:`neurocoach.robot.jaco.throw_to_joints` uses.
    """

    def __init__(self, geometry: RingThrowGeometry = DEFAULT_GEOMETRY,
                 robot: Jaco | None = None) -> None:
        self.geometry = geometry
        self.robot = robot or default_robot()
        self.spec = build_spec(geometry, self.robot)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._arm_qpos = np.array([m.jnt_qposadr[m.joint(f"joint_{i + 1}").id]
                                   for i in range(N_JOINTS)])
        self._arm_dof = np.array([m.jnt_dofadr[m.joint(f"joint_{i + 1}").id]
                                  for i in range(N_JOINTS)])
        ball_joint = m.joint("ball")
        self._ball_qpos = int(m.jnt_qposadr[ball_joint.id])
        self._ball_dof = int(m.jnt_dofadr[ball_joint.id])
        self._ball_geom = m.geom("ball").id
        self._ball_body = m.body("ball").id
        self._site = m.site(END_EFFECTOR_SITE).id
        self._box_mocap = int(m.body_mocapid[m.body("box").id])
        self._site_jac = np.zeros((3, m.nv))

    # -------------------------------------------------------------- kinematics
    def end_effector_position(self, q) -> np.ndarray:
        """MuJoCo's position of the grip point for Kinova angles ``q`` (6,), world (m)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (N_JOINTS,) or not np.all(np.isfinite(q)):
            raise InputError(f"q must be a finite array of shape (6,); got {q!r}.")
        d = self.data
        d.qpos[self._arm_qpos] = q
        mujoco.mj_kinematics(self.model, d)
        return d.site_xpos[self._site].copy()

    def end_effector_pose(self, q) -> np.ndarray:
        """MuJoCo's (4, 4) pose of the grip-point site for ``q`` (6,), world frame."""
        T = np.eye(4)
        T[:3, 3] = self.end_effector_position(q)
        T[:3, :3] = self.data.site_xmat[self._site].reshape(3, 3)
        return T

    def _site_velocity(self) -> np.ndarray:
        mujoco.mj_jacSite(self.model, self.data, self._site_jac, None, self._site)
        return self._site_jac @ self.data.qvel

    def set_box(self, distance_m: float, tilt_rad: float, pan_rad: float) -> None:
        """Place the box for one configuration (m, rad, rad)."""
        config = RingConfiguration(np.array([distance_m]), np.array([tilt_rad]),
                                   np.array([pan_rad]))
        self.data.mocap_pos[self._box_mocap] = ring_centre_m(config, self.geometry)[0]
        self.data.mocap_quat[self._box_mocap] = box_quaternion(tilt_rad, pan_rad)

    # ------------------------------------------------------------------ throws
    def throw(
        self,
        q,
        qdot,
        config: RingConfiguration,
        *,
        windup_s: float = 0.02,
        max_flight_s: float = 2.5,
        release_state: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> MujocoThrowOutcome:
        """Throw a batch: the arm releases the ball at ``q`` with ``qdot``, box per throw.

        Parameters
        ----------
        q, qdot : array-like of shape (n, 6)
            Release posture (rad, Kinova angles) and joint velocities (rad/s).
        config : RingConfiguration
            One box configuration per throw (length n).
        windup_s : float, default 0.02
            Seconds of the swing simulated before release, the ball carried.
        max_flight_s : float, default 2.5
            Flight time cap (s).
        release_state : (positions (n, 3), velocities (n, 3)), optional
            Release the ball from these states instead (no arm motion): for comparing
            MuJoCo's flight with the ring-throw solver on the same release.

        Returns
        -------
        MujocoThrowOutcome
        """
        check_float("windup_s", windup_s, min_value=0.0, max_value=1.0)
        check_float("max_flight_s", max_flight_s, min_value=0.01, max_value=10.0)
        n = len(config)
        if release_state is None:
            q = np.asarray(q, dtype=float)
            qdot = np.asarray(qdot, dtype=float)
            if q.ndim == 1:
                q, qdot = q[None], qdot[None]
            if q.shape != (n, N_JOINTS) or qdot.shape != q.shape:
                raise InputError(
                    f"q and qdot must have shape ({n}, {N_JOINTS}) (one per box); got "
                    f"{q.shape} and {qdot.shape}.")
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qdot))):
                raise InputError("q and qdot must be finite.")
            for i in range(n):
                self.robot.check_limits(q[i], f"q[{i}]")
        else:
            pos = np.asarray(release_state[0], dtype=float).reshape(-1, 3)
            vel = np.asarray(release_state[1], dtype=float).reshape(-1, 3)
            if pos.shape != (n, 3) or vel.shape != (n, 3):
                raise InputError(f"release_state must be two arrays of shape ({n}, 3).")
            if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
                raise InputError("release_state must be finite.")
        out = {k: [] for k in ("success", "miss", "cross", "contact", "land", "p0", "v0", "t")}
        for i in range(n):
            self._reset()  # before placing the box: a reset puts mocap bodies back
            self.set_box(float(config.distance_m[i]), float(config.tilt_rad[i]),
                         float(config.pan_rad[i]))
            if release_state is None:
                p0, v0 = self._carry(q[i], qdot[i], windup_s)
            else:
                p0, v0 = self._place_ball(pos[i], vel[i])
            res = self._fly(config.subset(np.array([i])), max_flight_s)
            for k, v in zip(("success", "miss", "cross", "contact", "land", "t"), res):
                out[k].append(v)
            out["p0"].append(p0)
            out["v0"].append(v0)
        return MujocoThrowOutcome(
            success=np.array(out["success"], dtype=bool),
            miss_radial_m=np.array(out["miss"], dtype=float),
            crossing_point_m=np.array(out["cross"], dtype=float).reshape(n, 3),
            contact_before_crossing=np.array(out["contact"], dtype=bool),
            landing_point_m=np.array(out["land"], dtype=float).reshape(n, 3),
            release_position_m=np.array(out["p0"]).reshape(n, 3),
            release_velocity_mps=np.array(out["v0"]).reshape(n, 3),
            flight_time_s=np.array(out["t"], dtype=float),
        )

    def _reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)

    def _place_ball(self, p, v) -> tuple[np.ndarray, np.ndarray]:
        d = self.data
        d.qpos[self._arm_qpos] = HOME_Q
        d.qpos[self._ball_qpos:self._ball_qpos + 3] = p
        d.qpos[self._ball_qpos + 3:self._ball_qpos + 7] = [1.0, 0.0, 0.0, 0.0]
        d.qvel[self._ball_dof:self._ball_dof + 3] = v
        mujoco.mj_forward(self.model, d)
        return np.array(p, float), np.array(v, float)

    def _carry(self, q, qdot, windup_s) -> tuple[np.ndarray, np.ndarray]:
        """Sweep the arm into the release posture, the ball held at the grip point."""
        m, d = self.model, self.data
        n_steps = int(round(windup_s / m.opt.timestep))
        b = self._ball_qpos
        for k in range(n_steps + 1):
            t = (k - n_steps) * m.opt.timestep  # <= 0; release at t = 0
            d.qpos[self._arm_qpos] = q + qdot * t
            d.qvel[self._arm_dof] = qdot
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            site_v = self._site_velocity()
            d.qpos[b:b + 3] = d.site_xpos[self._site]
            d.qpos[b + 3:b + 7] = [1.0, 0.0, 0.0, 0.0]
            d.qvel[self._ball_dof:self._ball_dof + 3] = site_v
            d.qvel[self._ball_dof + 3:self._ball_dof + 6] = 0.0
            if k < n_steps:
                mujoco.mj_step(m, d)
        p0 = d.site_xpos[self._site].copy()
        v0 = d.qvel[self._ball_dof:self._ball_dof + 3].copy()
        d.qvel[self._arm_dof] = 0.0  # the arm stops at release (kinematic, gravcomp)
        mujoco.mj_forward(m, d)
        return p0, v0

    def _fly(self, config: RingConfiguration, max_flight_s: float):
        m, d = self.model, self.data
        g = self.geometry
        h = g.ring_height_m
        centre = ring_centre_m(config, g)[0]
        rot = d.mocap_quat[self._box_mocap]
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, rot)
        R = R.reshape(3, 3)
        L_in = BOX_HALF_WIDTH_M - WALL_THICKNESS_M - g.ball_radius_m * 0.5
        z_top, z_bottom = -2 * g.ball_radius_m, -BOX_DEPTH_M + 3 * g.ball_radius_m
        r00, r10, r20, r01, r11, r21, r02, r12, r22 = (float(x) for x in R.ravel())
        cx, cy, cz = (float(x) for x in centre)
        near_z = cz + BOX_HALF_WIDTH_M + 0.1  # above this the ball cannot be inside
        floor_z = g.ball_radius_m + 0.005
        b = self._ball_qpos
        qpos, qvel = d.qpos, d.qvel
        bd = self._ball_dof
        crossing = np.full(3, np.nan)
        land = np.full(3, np.nan)
        contact_before = touched = crossed = success = False
        t0 = d.time
        prev_p = qpos[b:b + 3].copy()
        prev_v = qvel[bd:bd + 3].copy()
        pz = float(prev_p[2])
        step = mujoco.mj_step
        dt = m.opt.timestep
        g_z = -float(g.gravity_mps2)
        k = float(g.drag_per_m)
        for _ in range(int(np.ceil(max_flight_s / dt))):
            vx0, vy0, vz0 = float(qvel[bd]), float(qvel[bd + 1]), float(qvel[bd + 2])
            step(m, d)
            x, y, z = float(qpos[b]), float(qpos[b + 1]), float(qpos[b + 2])
            if not touched and z < near_z:
                # A contact shows as a change of velocity that gravity and drag cannot
                # give; d.ncon alone misses contacts that exist only inside RK4's stages.
                drag = k * (vx0 * vx0 + vy0 * vy0 + vz0 * vz0) ** 0.5
                off = (abs(float(qvel[bd]) - vx0 + dt * drag * vx0)
                       + abs(float(qvel[bd + 1]) - vy0 + dt * drag * vy0)
                       + abs(float(qvel[bd + 2]) - vz0 - dt * (g_z - drag * vz0)))
                if d.ncon > 0 or off > _CONTACT_DV_MPS:
                    touched = True
                    land = np.array([x, y, z])
            if not crossed:
                if pz > h >= z:
                    crossing = _hermite_crossing(prev_p, prev_v, qpos[b:b + 3].copy(),
                                                 qvel[bd:bd + 3].copy(), dt, h)
                    crossed, contact_before = True, touched
                else:
                    prev_p = qpos[b:b + 3].copy()
                    prev_v = qvel[bd:bd + 3].copy()
            pz = z
            if z < near_z:
                ux, uy, uz = x - cx, y - cy, z - cz
                lx = r00 * ux + r10 * uy + r20 * uz
                ly = r01 * ux + r11 * uy + r21 * uz
                lz = r02 * ux + r12 * uy + r22 * uz
                inside = abs(lx) < L_in and abs(ly) < L_in and -BOX_DEPTH_M < lz < z_top
                if inside and (lz < z_bottom or abs(float(qvel[bd + 2])) + abs(
                        float(qvel[bd])) + abs(float(qvel[bd + 1])) < 0.05):
                    success = True
                    break
                if z < floor_z and not inside:
                    break  # on the room floor
                if touched and not inside and abs(float(qvel[bd])) + abs(
                        float(qvel[bd + 1])) + abs(float(qvel[bd + 2])) < 0.01:
                    break  # at rest outside the box (on its top)
        else:
            logger.debug("flight reached max_flight_s=%g s at %s", max_flight_s,
                         qpos[b:b + 3].round(3).tolist())
        if crossed:
            miss = float(np.hypot(crossing[0] - centre[0], crossing[1] - centre[1]))
        elif touched:  # stopped on the box top, above the ring height: where it lies
            miss = float(np.hypot(qpos[b] - centre[0], qpos[b + 1] - centre[1]))
        else:
            miss = np.inf
        return success, miss, crossing, contact_before, land, d.time - t0
