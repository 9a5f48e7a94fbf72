"""The PrecisionBall simulator: Fetch driven through its mocap weld, as FetchSlide drives it.

One :class:`PrecisionBallSim` owns a compiled scene (``mujoco.MjModel``), its
``mujoco.MjData`` and the index arrays that make a step cheap. An action is
FetchSlide's: the mocap body is put at the gripper's current position plus the asked
displacement (gymnasium-robotics' ``reset_mocap2body_xpos`` then ``mocap_pos +=``),
with the gripper held pointing down, and the physics runs 25 simulator steps.

Touches: one contact sensor per ball counts the robot's contacts with it. An action
reports the balls it *acted on*: a contact began during it (after 10 ms without
one), or there was contact after its first 20 ms; a push that starts late in one
action and ends within the first 20 ms of the next is one action, a push that goes
on longer (carrying or dribbling the ball) is one more action each time. While no
low robot link is within 0.30 m of a ball's surface the 25 steps run in one
``mj_step`` call and only the last step's sensors are read (a link cannot cover
0.30 m in 0.05 s: the gripper moves at most about 1 m/s); otherwise the sensors are
read after every simulator step.
"""

from __future__ import annotations

import logging

import mujoco
import numpy as np

from neurocoach.world.precision_ball.physics import (
    ACTION_PERIOD_S,
    MAX_GRIPPER_STEP_M,
    SUBSTEPS_PER_ACTION,
)
from neurocoach.world.precision_ball.scene import (
    COURT_TOP_Z,
    COURT_X,
    COURT_Y,
    FETCH_INITIAL_SLIDES,
    GRIPPER_QUAT,
    GRIPPER_START,
    SceneConfig,
    build_model,
    parking_position,
)

logger = logging.getLogger(__name__)

__all__ = ["CAMERA", "PrecisionBallSim", "quat_to_euler"]

#: Free camera of the rendered frames: gymnasium-robotics' Fetch ``DEFAULT_CAMERA_CONFIG``
#: with the look-at point moved to the court's centre.
CAMERA = {"distance": 2.5, "azimuth": 132.0, "elevation": -14.0, "lookat": (1.32, 0.75, 0.45)}
#: Distance (m) from a robot link's origin to a ball's surface below which the touch
#: check runs at every simulator step.
_TOUCH_GATE_M = 0.30
#: Robot bodies whose origins gate the per-step touch check (the low end of the arm).
_GATE_BODIES = ("robot0:gripper_link", "robot0:wrist_roll_link", "robot0:wrist_flex_link",
                "robot0:forearm_roll_link", "robot0:r_gripper_finger_link",
                "robot0:l_gripper_finger_link")
#: Simulator steps without contact after which a new contact is a new touch (10 ms:
#: soft contacts flicker for a step or two while a ball is pushed).
_FREE_STEPS = 5
#: Simulator steps at the start of an action in which a contact carried on from the
#: previous action may still end without counting as a new action (20 ms: a strike's
#: push fades within them once the gripper is told to stop).
_GRACE_STEPS = 10
#: Simulator steps the robot is given to settle at its start pose when a sim is built.
_SETTLE_STEPS = 1500


def quat_to_euler(quat: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (rad; z-y-x intrinsic) of unit quaternions ``(w, x, y, z)``.

    Parameters
    ----------
    quat : ndarray, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 3)
    """
    q = np.asarray(quat, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    out = np.empty(q.shape[:-1] + (3,))
    out[..., 0] = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    out[..., 1] = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    out[..., 2] = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return out


class PrecisionBallSim:
    """A PrecisionBall scene in MuJoCo, with FetchSlide's mocap control.

    Parameters
    ----------
    config : SceneConfig
        Ball set, court friction and rolling resistance, ball counts.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
    ball_names : tuple of str
        ``("jack", "red0", ..., "blue0", ...)``; ball indices follow this order.
    colours : tuple of str
        ``"jack"``, ``"red"`` or ``"blue"`` for each ball.
    radii : ndarray, shape (n_balls,)
        Ball radii (m).
    """

    def __init__(self, config: SceneConfig) -> None:
        self.config = config
        self.model = build_model(config)
        self.data = mujoco.MjData(self.model)
        m = self.model
        balls = config.balls
        self.ball_names = tuple(b[0] for b in balls)
        self.colours = tuple(b[1] for b in balls)
        self.radii = np.array([b[2].radius_m for b in balls])
        self.n_balls = len(balls)
        self.red = np.array([i for i, c in enumerate(self.colours) if c == "red"], dtype=int)
        self.blue = np.array([i for i, c in enumerate(self.colours) if c == "blue"], dtype=int)
        self._colour_rank = [self.colours[:i].count(c) for i, c in enumerate(self.colours)]
        joints = [m.joint(f"{n}:joint") for n in self.ball_names]
        qadr = np.array([int(m.jnt_qposadr[j.id]) for j in joints])
        vadr = np.array([int(m.jnt_dofadr[j.id]) for j in joints])
        self._q_xyz = qadr[:, None] + np.arange(3)
        self._q_quat = qadr[:, None] + 3 + np.arange(4)
        self._v_lin = vadr[:, None] + np.arange(3)
        self._v_ang = vadr[:, None] + 3 + np.arange(3)
        self._ball_body = np.array([m.body(n).id for n in self.ball_names])
        self._gate_bodies = np.array([m.body(n).id for n in _GATE_BODIES])
        self._grip_site = m.site("robot0:grip").id
        self._gripper_body = m.body("robot0:gripper_link").id
        robot_joints = [j for j in range(m.njnt) if m.joint(j).name.startswith("robot0:")]
        self._robot_q = np.array([int(m.jnt_qposadr[j]) for j in robot_joints])
        self._robot_v = np.array([int(m.jnt_dofadr[j]) for j in robot_joints])
        self._vel6 = np.zeros(6)
        self._touch_data = self.data.sensordata[: self.n_balls]
        self._no_touch = np.zeros(self.n_balls).tobytes()
        self._forget_contacts()
        self._renderer: mujoco.Renderer | None = None
        self._camera: mujoco.MjvCamera | None = None
        self._settle_robot()

    # -- start pose ---------------------------------------------------------------
    def _settle_robot(self) -> None:
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        for name, value in FETCH_INITIAL_SLIDES.items():
            d.qpos[m.jnt_qposadr[m.joint(name).id]] = value
        d.mocap_quat[0] = GRIPPER_QUAT
        # With the gripper pointing down, the grip site sits 2 cm below its link origin.
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, np.asarray(GRIPPER_QUAT))
        site_local = m.site_pos[self._grip_site]
        site_offset = rot.reshape(3, 3) @ site_local
        self._mocap_start = np.asarray(GRIPPER_START) - site_offset
        d.mocap_pos[0] = self._mocap_start
        mujoco.mj_step(m, d, nstep=_SETTLE_STEPS)
        self._robot_qpos0 = d.qpos[self._robot_q].copy()
        self.grip_start = d.site_xpos[self._grip_site].copy()
        logger.debug("Fetch settled with its grip site at %s", self.grip_start)

    def reset(self) -> None:
        """Reset time, every velocity and the warm start; robot to its start pose; balls parked."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self._robot_q] = self._robot_qpos0
        d.mocap_pos[0] = self._mocap_start
        d.mocap_quat[0] = GRIPPER_QUAT
        for i in range(self.n_balls):
            self.park_ball(i)
        self._forget_contacts()
        mujoco.mj_forward(m, d)

    def reset_robot(self) -> None:
        """Put the robot back at its start pose, at rest, leaving the balls as they are."""
        d = self.data
        d.qpos[self._robot_q] = self._robot_qpos0
        d.qvel[self._robot_v] = 0.0
        d.mocap_pos[0] = self._mocap_start
        d.mocap_quat[0] = GRIPPER_QUAT
        self._forget_contacts()
        self.wake()

    # -- balls ----------------------------------------------------------------------
    def place_ball(self, i: int, xy: np.ndarray) -> None:
        """Put ball ``i`` at rest on the court at ``xy`` (m). Call :meth:`wake` after."""
        d = self.data
        d.qpos[self._q_xyz[i]] = (xy[0], xy[1], COURT_TOP_Z + self.radii[i])
        d.qpos[self._q_quat[i]] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[self._v_lin[i]] = 0.0
        d.qvel[self._v_ang[i]] = 0.0

    def launch_ball(self, i: int, xy: np.ndarray, velocity_xy: np.ndarray,
                    rolling: bool = True) -> None:
        """Put ball ``i`` on the court at ``xy`` moving at ``velocity_xy`` (m/s): rolling
        without slipping, or (``rolling=False``) sliding without spin as if struck."""
        self.place_ball(i, xy)
        d = self.data
        vx, vy = float(velocity_xy[0]), float(velocity_xy[1])
        d.qvel[self._v_lin[i]] = (vx, vy, 0.0)
        if rolling:
            # omega = z x v / R (world frame); the unit quaternion makes local = world.
            d.qvel[self._v_ang[i]] = (-vy / self.radii[i], vx / self.radii[i], 0.0)

    def park_ball(self, i: int) -> None:
        """Put ball ``i`` out of play, at rest on the floor beside the court."""
        d = self.data
        colour = self.colours[i]
        d.qpos[self._q_xyz[i]] = parking_position(colour, self._colour_rank[i], self.radii[i])
        d.qpos[self._q_quat[i]] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[self._v_lin[i]] = 0.0
        d.qvel[self._v_ang[i]] = 0.0

    def wake(self) -> None:
        """Make every body awake again after positions were set by hand, then forward."""
        m, d = self.model, self.data
        if self.config.sleep:
            spec = mujoco.mjtState.mjSTATE_INTEGRATION
            state = np.empty(mujoco.mj_stateSize(m, spec))
            mujoco.mj_getState(m, d, state, spec)
            mujoco.mj_resetData(m, d)
            mujoco.mj_setState(m, d, state, spec)
        mujoco.mj_forward(m, d)

    def positions(self) -> np.ndarray:
        """Ball centres (n_balls, 3), m."""
        return self.data.qpos[self._q_xyz]

    def linear_velocities(self) -> np.ndarray:
        """Ball centre velocities (n_balls, 3), m/s, world frame."""
        return self.data.qvel[self._v_lin]

    def angular_velocities(self, balls: np.ndarray | list[int] | None = None) -> np.ndarray:
        """Angular velocities (n, 3), rad/s, world frame, of ``balls`` (all by default)."""
        d = self.data
        idx = slice(None) if balls is None else balls
        local = d.qvel[self._v_ang[idx]]
        rot = d.xmat[self._ball_body[idx]].reshape(-1, 3, 3)
        return np.einsum("nij,nj->ni", rot, local)

    def eulers(self, balls: np.ndarray | list[int] | None = None) -> np.ndarray:
        """Orientations as roll, pitch, yaw (n, 3), rad, of ``balls`` (all by default)."""
        idx = slice(None) if balls is None else balls
        return quat_to_euler(self.data.qpos[self._q_quat[idx]])

    def on_court(self) -> np.ndarray:
        """Whether each ball's centre is above the court's top (n_balls,), bool."""
        p = self.positions()
        return ((p[:, 0] >= COURT_X[0]) & (p[:, 0] <= COURT_X[1])
                & (p[:, 1] >= COURT_Y[0]) & (p[:, 1] <= COURT_Y[1])
                & (p[:, 2] >= COURT_TOP_Z))

    # -- gripper --------------------------------------------------------------------
    def grip_position(self) -> np.ndarray:
        """Grip site position (3,), m."""
        return self.data.site_xpos[self._grip_site].copy()

    def grip_velocities(self) -> tuple[np.ndarray, np.ndarray]:
        """Grip site linear (m/s) and angular (rad/s) velocity, world frame."""
        mujoco.mj_objectVelocity(self.model, self.data, mujoco.mjtObj.mjOBJ_SITE,
                                 self._grip_site, self._vel6, 0)
        return self._vel6[3:].copy(), self._vel6[:3].copy()

    # -- stepping -------------------------------------------------------------------
    def act(self, displacement_m: np.ndarray) -> np.ndarray:
        """Ask the gripper to move by ``displacement_m`` (3,) and run one action (0.05 s).

        Returns
        -------
        ndarray of bool, shape (n_balls,)
            Which balls the robot acted on during the action (see :meth:`advance`).
        """
        d = self.data
        d.mocap_pos[0] = d.xpos[self._gripper_body] + displacement_m
        d.mocap_quat[0] = GRIPPER_QUAT
        return self.advance(SUBSTEPS_PER_ACTION)

    def move_gripper(self, target_m: np.ndarray, max_actions: int = 40,
                     tolerance_m: float = 0.002) -> int:
        """Drive the grip site to ``target_m`` (3,) by actions of at most 0.05 m an axis,
        before an episode (a start pose other than :data:`GRIPPER_START`).

        Call with the balls parked (:meth:`reset`): nothing is touched on the way. The
        gripper then holds still for two actions, its joints are set at rest and the
        contacts forgotten (the simulator's clock keeps the time the drive took; nothing
        reads it). A grip site left more than 5 mm short is logged. Returns the actions
        taken (at most ``max_actions`` + 2).
        """
        target = np.asarray(target_m, dtype=float)
        n = 0
        while n < max_actions:
            delta = target - self.grip_position()
            if np.linalg.norm(delta) <= tolerance_m:
                break
            self.act(np.clip(delta, -MAX_GRIPPER_STEP_M, MAX_GRIPPER_STEP_M))
            n += 1
        for _ in range(2):
            self.act(np.zeros(3))
        short = float(np.linalg.norm(target - self.grip_position()))
        if short > 0.005:
            logger.warning("the gripper stopped %.1f mm short of %s", 1e3 * short, target)
        self.data.qvel[self._robot_v] = 0.0
        self._forget_contacts()
        mujoco.mj_forward(self.model, self.data)
        return n + 2

    def advance(self, n_steps: int) -> np.ndarray:
        """Run ``n_steps`` simulator steps; return which balls the robot acted on (bool).

        The robot *acts on* a ball in a run of steps when a contact with it begins
        (after more than :data:`_FREE_STEPS` steps without one), or when there is
        contact after the run's first :data:`_GRACE_STEPS` steps; a contact carried on
        from the previous run that ends within them belongs to that run.
        """
        m, d = self.model, self.data
        touch = self._touch_data
        if not self._robot_near_a_ball():
            mujoco.mj_step(m, d, nstep=n_steps)
            self._clock += n_steps
            if touch.tobytes() == self._no_touch:
                self._contact[:] = False
                self._touching = False
                return np.zeros(self.n_balls, dtype=bool)
            now = touch > 0
            self._last_contact[now] = self._clock
            self._contact = now
            self._touching = True
            return now
        acted = np.zeros(self.n_balls, dtype=bool)
        for k in range(n_steps):
            mujoco.mj_step(m, d)
            self._clock += 1
            if touch.tobytes() == self._no_touch:
                if self._touching:
                    self._contact[:] = False
                    self._touching = False
                continue
            now = touch > 0
            acted |= now & ~self._contact & (self._clock - self._last_contact > _FREE_STEPS)
            if k >= _GRACE_STEPS:
                acted |= now
            self._last_contact[now] = self._clock
            self._contact = now
            self._touching = True
        return acted

    def _robot_near_a_ball(self) -> bool:
        links = self.data.xpos[self._gate_bodies]
        balls = self.positions()
        gap = np.linalg.norm(links[:, None, :] - balls[None, :, :], axis=-1) - self.radii
        return bool(gap.min() < _TOUCH_GATE_M)

    def _forget_contacts(self) -> None:
        self._contact = np.zeros(self.n_balls, dtype=bool)
        self._touching = False
        self._clock = 0
        self._last_contact = np.full(self.n_balls, -10 * _FREE_STEPS, dtype=np.int64)

    def settle(self, max_steps: int, speed_mps: float = 0.005) -> int:
        """Run actions with the gripper held still until every ball on the court is slower
        than ``speed_mps``, at most ``max_steps`` actions; return the actions run."""
        for k in range(max_steps):
            if self.at_rest(speed_mps):
                return k
            self.data.mocap_pos[0] = self.data.xpos[self._gripper_body]
            self.advance(SUBSTEPS_PER_ACTION)
        return max_steps

    def at_rest(self, speed_mps: float = 0.005) -> bool:
        """Whether every ball on the court moves slower than ``speed_mps``."""
        v = np.linalg.norm(self.linear_velocities(), axis=1)
        return bool(np.all(v[self.on_court()] < speed_mps))

    # -- state copies for planners ---------------------------------------------------
    def snapshot(self) -> tuple[mujoco.MjData, tuple]:
        """A copy of the whole simulator state (``mujoco.MjData`` and touch tracking)."""
        copy = mujoco.MjData(self.model)
        mujoco.mj_copyData(copy, self.model, self.data)
        return copy, (self._contact.copy(), self._touching, self._clock,
                      self._last_contact.copy())

    def restore(self, snapshot: tuple[mujoco.MjData, tuple]) -> None:
        """Return to a state taken by :meth:`snapshot` of this sim or one of the same config."""
        data, (contact, touching, clock, last) = snapshot
        mujoco.mj_copyData(self.data, self.model, data)
        self._contact = contact.copy()
        self._touching = touching
        self._clock = clock
        self._last_contact = last.copy()

    # -- rendering ------------------------------------------------------------------
    def render(self, width: int, height: int) -> np.ndarray:
        """An RGB frame (height, width, 3), uint8, from :data:`CAMERA`."""
        size = (width, height)
        if self._renderer is None or (self._renderer.width, self._renderer.height) != size:
            self.close()
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
            cam = mujoco.MjvCamera()
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.distance = CAMERA["distance"]
            cam.azimuth = CAMERA["azimuth"]
            cam.elevation = CAMERA["elevation"]
            cam.lookat[:] = CAMERA["lookat"]
            self._camera = cam
        self._renderer.update_scene(self.data, camera=self._camera)
        return self._renderer.render()

    def close(self) -> None:
        """Release the renderer's OpenGL context, if one was made."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    @property
    def action_period_s(self) -> float:
        """Simulated time of one action (s)."""
        return ACTION_PERIOD_S
