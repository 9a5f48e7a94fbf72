"""Gymnasium environment ``neurocoach/PrecisionBall-v0``: bocce and boccia for a Fetch arm.

Seed 002's *PrecisionBall*: FetchSlide's robot and table turned into a court with a
white jack, the robot's red ball and the opponent's blue balls
(:mod:`neurocoach.world.precision_ball.scene`), driven by our own code over the
``mujoco`` bindings (:mod:`neurocoach.world.precision_ball.sim`).

Frozen for v0 (any change to a published world is a new version id)
--------------------------------------------------------------------
* Court: FetchSlide's table, 1.25 m x 0.90 m (x in [0.699, 1.949], y in
  [0.300, 1.200], top at z = 0.40 m); sliding friction ``friction`` (0.1 default,
  the seed's wood; 0.4, 0.7, 1.0 the seed's others; any value in (0, 2]) and rolling
  resistance ``rolling_resistance`` (C_rr 0.04, deceleration 0.28 m/s^2).
* Balls (``ball=``): ``"default"`` red/blue 920 g, 0.11 m and jack 275 g, 0.11 m;
  ``"bocce"`` 920 g, 0.11 m and a 0.05 m, 86 g jack; ``"boccia"`` all 275 g, 0.135 m.
* Robot: the gripper starts at (0.75, 0.75, 0.46) m every episode, pointing down,
  fingers fixed; reach at ball-centre height x in [0.75, 1.15], y in [0.40, 1.10] m.
* Spawns (uniform, re-drawn until balls keep clear of each other and the gripper):
  red ball x in [0.95, 1.05], y in [0.55, 0.95] (within reach); jack within reach in
  stage 2, anywhere on the court less 0.10 m at each edge (x in [0.80, 1.85],
  y in [0.40, 1.10]) in stages 1 and 3; ``n_opponent`` blue balls (2 by default,
  0-4) anywhere on that court region. The jack starts 0.15 m or more (surfaces)
  from the red ball, every ball 0.15 m or more (centres, horizontally) plus its
  radius from the gripper.
* Time: one action is held 0.05 s (25 simulator steps of 0.002 s); time limit 80
  actions (4 s). The seed gives both "four seconds (2000 timesteps)" and reward
  plateaus of -50 and -30 that suggest 50-action episodes; we keep its stated 4 s
  because a ball struck at the gripper's top speed needs 2.5-2.8 s to stop after
  the 0.3-1 s the gripper takes to reach and strike it, so 2.5 s episodes would end
  with balls still rolling (the plateaus are means that early ends pull up). The env
  truncates by itself (its spec has no ``max_episode_steps``).

Stages (``stage=``)
-------------------
1. Reach the red ball: ``achieved_goal`` is the grip site, ``desired_goal`` the red
   ball's centre; success within 0.05 m of the ball's surface.
2. Throw the red ball to a jack within reach; 3. to a jack anywhere on the court:
   ``achieved_goal`` is the red ball's centre, ``desired_goal`` the jack's centre;
   success when the two balls' surfaces are less than 0.05 m apart.

The seed's 0.05 m threshold is read between surfaces: between centres two touching
0.11 m balls are 0.11 m apart and a 0.05 m centre threshold could never be met. In
centre distance the threshold is :attr:`PrecisionBallEnv.distance_threshold`
(0.16 m for ``"default"``, 0.13 m ``"bocce"``, 0.185 m ``"boccia"``; stage 1: the ball
radius + 0.05 m).

Dynamics and reward (seed 002, Section IV)
------------------------------------------
* Action ``Box(-1, 1, (3,), float32)``: the gripper's relative target position,
  times 0.05 m (FetchSlide's scale), held for 0.05 s. Actions outside the box or not
  finite raise :class:`neurocoach._validate.InputError` (nothing is clipped).
* Reward per action: 0 if the goal is met, else -1 (sparse, the seed's), plus
  ``info["penalty"]``: -50 for each action after the first that touches the red ball
  (the seed's "one action per red ball"; a contact that starts in one action and
  ends within the first 20 ms of the next is one action, a longer one counts again) and
  -50 for each action that touches the jack or a blue ball (a foul in bocce; without
  it a policy could carry the jack to its ball).
* Termination: the goal met at the end of 2 consecutive actions (the seed's 50
  simulator steps), or a ball in play leaving the court. Leaving the court also adds
  -1 for each action left to the time limit to ``info["penalty"]``: ending an episode
  early must not pay better than failing to its end, else with -1 per step the
  quickest way out is to knock a ball off the table.
* ``our_penalties=False`` (a training-time ablation, issue 23): the seed's reward only.
  The foul (-50 for touching the jack or a blue ball) and the end of the episode when a
  ball leaves the court, with its -1 per action left, are ours; without them only the
  seed's -50 for touching the red ball in a second action stays, and an episode whose
  ball left the court plays on to its time limit at -1 per action (ending it early
  without the penalty would pay better than failing). ``neurocoach/PrecisionBall-v0``
  keeps both (``True``).
* ``near_ball_start=p`` (a training-time start distribution, issue 23): in a fraction
  ``p`` of the episodes the gripper starts near the red ball instead of at
  :data:`GRIPPER_START`: its grip site at the ball centre's height, 0.07-0.12 m beyond
  the ball's surface (clear of the palm, which reaches 0.063 m from the grip site) in a
  uniform direction, inside the reach; it is driven there by actions before the balls
  are placed, and the jack and the blue balls are placed clear of it. Andrychowicz et
  al. (2017) start half of pick-and-place's training episodes with the object in hand.
  ``0`` (v0's) draws nothing more, so its episodes are unchanged.
* ``jack_spread=w`` (stage 3, a training-time curriculum, issue 23): the jack appears in
  the rectangle whose bounds lie ``w`` of the way from stage 2's (within reach) to stage
  3's (the court less 0.10 m): stage 2's jack at ``0``, v0's at ``1`` (the default, whose
  episodes are unchanged). :meth:`PrecisionBallEnv.set_jack_spread` changes it between
  episodes, so a training run can widen it as it learns.
* ``modified_reward=True`` (stages 2 and 3): the seed's modified reward, success only
  when the red ball is also at least as close to the jack as the opponent's closest
  ball.

:meth:`PrecisionBallEnv.compute_reward` reproduces every step reward from
``achieved_goal``, ``desired_goal`` and ``info`` and takes batches (``info`` a
sequence of dicts), so hindsight relabelling works.

Observation (``Dict``, float64)
-------------------------------
``observation`` (39,) holds the seed's 13 variables, 3 numbers each (velocities
multiplied by the action period 0.05 s, as Fetch does: metres or radians per action):

==  ========================================  =====
 #  variable                                  slice
==  ========================================  =====
 1  gripper position (world)                  0:3
 2  gripper linear velocity                   3:6
 3  gripper angular velocity                  6:9
 4  red ball position                         9:12
 5  red ball position relative to gripper     12:15
 6  blue ball position                        15:18
 7  blue ball position relative to gripper    18:21
 8  red ball rotation (roll, pitch, yaw)      21:24
 9  blue ball rotation                        24:27
10  red ball linear velocity                  27:30
11  blue ball linear velocity                 30:33
12  red ball angular velocity                 33:36
13  blue ball angular velocity                36:39
==  ========================================  =====

"The blue ball" is the opponent's ball closest to the jack (its best); its slots are
zeros while no blue ball is on the court. ``observe_opponents=True`` (off by default,
so v0's observation stays the seed's) adds a fourth key, ``opponents``
(3 n_opponent,): every blue ball's centre (x, y, z per ball), so that a policy can see
a ball that blocks the way to the jack while another lies closer to it.

The seed's goals are distances (achieved: the distance to the jack; desired: 0 +- 0.05
m); ours are positions, as in Fetch, and the seed's achieved distance is
``norm(achieved_goal - desired_goal)`` (minus the radii), its desired 0 is
``achieved_goal == desired_goal``. Positions as goals let
hindsight relabelling substitute any reached position as a goal.

Rendering: ``render_mode="rgb_array"`` gives (height, width, 3) uint8 frames from
MuJoCo's offscreen renderer (set ``MUJOCO_GL=egl`` before ``mujoco`` is imported on
a machine without a display).
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.world.precision_ball.physics import (
    ACTION_PERIOD_S,
    DEFAULT_BALL,
    DEFAULT_FRICTION,
    HOLD_ACTIONS,
    MAX_GRIPPER_STEP_M,
    REPEAT_TOUCH_PENALTY,
    ROLLING_RESISTANCE,
    SURFACE_GAP_THRESHOLD_M,
    TIME_LIMIT_STEPS,
    check_stage,
)
from neurocoach.world.precision_ball.scene import (
    COURT_SPAWN,
    COURT_TOP_Z,
    GRIPPER_START,
    JACK_SPAWN_STAGE2,
    REACH,
    RED_SPAWN,
    Region,
    SceneConfig,
)
from neurocoach.world.precision_ball.sim import PrecisionBallSim

logger = logging.getLogger(__name__)

__all__ = ["OBSERVATION_SLICES", "PrecisionBallEnv", "check_action"]

#: Where each of the seed's 13 variables sits in ``observation``.
OBSERVATION_SLICES = {
    "grip_pos": slice(0, 3), "grip_velp": slice(3, 6), "grip_velr": slice(6, 9),
    "red_pos": slice(9, 12), "red_rel_pos": slice(12, 15),
    "blue_pos": slice(15, 18), "blue_rel_pos": slice(18, 21),
    "red_rot": slice(21, 24), "blue_rot": slice(24, 27),
    "red_velp": slice(27, 30), "blue_velp": slice(30, 33),
    "red_velr": slice(33, 36), "blue_velr": slice(36, 39),
}
_OBS_SIZE = 39
#: Clearance (m) between the surfaces of a freshly placed jack and the red ball.
_JACK_CLEARANCE_M = 0.15
#: Clearance (m) between the surfaces of other freshly placed balls.
_BALL_CLEARANCE_M = 0.02
#: Horizontal distance (m) from the gripper's start to a fresh ball's surface.
_GRIPPER_CLEARANCE_M = 0.15
#: A near-ball start's grip site: this far (m) beyond the red ball's surface, plus up to
#: :data:`_NEAR_BALL_SPREAD_M` (the palm reaches 0.063 m from the grip site).
_NEAR_BALL_GAP_M = 0.07
_NEAR_BALL_SPREAD_M = 0.05
#: Where a near-ball start's grip site may be: the reach less 1 cm (it holds within 1 cm).
_NEAR_BALL_REACH = Region(x=(REACH.x[0] + 0.01, REACH.x[1] - 0.01),
                          y=(REACH.y[0] + 0.01, REACH.y[1] - 0.01))
_RENDER_SIZE_RANGE = (16, 1280)


def check_action(action: Any) -> np.ndarray:
    """Return ``action`` as three finite floats in [-1, 1], else raise :class:`InputError`."""
    a = np.asarray(action, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.any(np.abs(a) > 1.0):
        shown = np.array2string(np.asarray(action, dtype=object).ravel(), separator=", ")
        raise InputError(
            f"action must be 3 finite numbers in [-1, 1]; got {shown} "
            f"(shape {np.shape(action)})."
        )
    return a


def _info_fields(info: Any, shape: tuple[int, ...], n_opp: int
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Penalties (shape) and opponent positions (shape + (n_opp, 3)) from step infos."""
    if info is None:
        return np.zeros(shape), np.full(shape + (n_opp, 3), np.inf)
    if isinstance(info, Mapping):
        infos = [info]
    else:
        infos = list(np.asarray(info, dtype=object).ravel())
    penalty = np.array([float(i.get("penalty", 0.0)) for i in infos])
    opp = np.array([np.asarray(i.get("opponent_positions", np.full((n_opp, 3), np.inf)),
                               dtype=float).reshape(n_opp, 3) for i in infos])
    if len(infos) == 1:
        return np.broadcast_to(penalty[0], shape).copy(), np.broadcast_to(
            opp[0], shape + (n_opp, 3)).copy()
    return penalty.reshape(shape), opp.reshape(shape + (n_opp, 3))


class PrecisionBallBase(gym.Env):
    """What the single-throw stages and the whole game share: spaces, observation,
    rewards, touch accounting, rendering and state copies for planners.

    Subclasses set ``self.sim``, ``self.distance_threshold``, ``self.modified_reward``
    and ``self._active_red`` (the index of the robot's ball in play) and implement
    ``reset`` and ``step``.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": round(1.0 / ACTION_PERIOD_S)}

    def _setup(self, config: SceneConfig, render_mode: str | None, width: int,
               height: int, observe_opponents: bool = False) -> None:
        if render_mode is not None:
            check_option("render_mode", render_mode, [None, *self.metadata["render_modes"]])
        self.render_mode = render_mode
        self.width = check_int("width", width, min_value=_RENDER_SIZE_RANGE[0],
                               max_value=_RENDER_SIZE_RANGE[1])
        self.height = check_int("height", height, min_value=_RENDER_SIZE_RANGE[0],
                                max_value=_RENDER_SIZE_RANGE[1])
        self.sim = PrecisionBallSim(config)
        self._n_opp = config.n_blue
        self.observe_opponents = bool(observe_opponents)
        box = spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float64)
        keys = {
            "observation": spaces.Box(-np.inf, np.inf, shape=(_OBS_SIZE,), dtype=np.float64),
            "achieved_goal": box,
            "desired_goal": box,
        }
        if self.observe_opponents:
            keys["opponents"] = spaces.Box(-np.inf, np.inf, shape=(3 * self._n_opp,),
                                           dtype=np.float64)
        self.observation_space = spaces.Dict(keys)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self._active_red = int(self.sim.red[0])
        self._red_actions = 0
        self._steps = 0
        self._hold = 0
        self._started = False

    # -- rewards ----------------------------------------------------------------------
    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        """Step reward(s) from goals and step info(s); vectorised over leading axes.

        Parameters
        ----------
        achieved_goal, desired_goal : array_like, shape (..., 3)
            Positions (m).
        info : dict, sequence of dicts, or None
            Step info(s): ``penalty`` is added, ``opponent_positions`` (n_opponent, 3;
            ``inf`` rows for balls off the court) decides the modified reward.

        Returns
        -------
        ndarray of float64, shape (...)
            0 or -1 (goal met or not), plus the penalties.
        """
        a = np.asarray(achieved_goal, dtype=float)
        g = np.asarray(desired_goal, dtype=float)
        shape = np.broadcast_shapes(a.shape, g.shape)[:-1]
        penalty, opp = _info_fields(info, shape, self._n_opp)
        return np.where(self._goal_met(a, g, opp), 0.0, -1.0) + penalty

    def _goal_met(self, a: np.ndarray, g: np.ndarray, opp: np.ndarray) -> np.ndarray:
        """Whether each goal is met; ``opp`` (..., n_opponent, 3) for the modified reward."""
        d = np.sqrt(np.sum((a - g) ** 2, axis=-1))
        success = d < self.distance_threshold
        if self.modified_reward and self._n_opp:
            od = np.sqrt(np.sum((opp - g[..., None, :]) ** 2, axis=-1))
            success &= d <= np.min(od, axis=-1)
        return success

    # -- observation ------------------------------------------------------------------
    def _best_blue(self, pos: np.ndarray, on: np.ndarray) -> int | None:
        """Index of the blue ball on the court closest to the jack, or None."""
        blue = self.sim.blue
        if not len(blue) or not on[blue].any():
            return None
        d = np.sum((pos[blue] - pos[0]) ** 2, axis=1)
        d[~on[blue]] = np.inf
        return int(blue[int(np.argmin(d))])

    def _opponent_positions(self, pos: np.ndarray, on: np.ndarray) -> np.ndarray:
        p = pos[self.sim.blue].copy()
        p[~on[self.sim.blue]] = np.inf
        return p

    def _goals(self, pos: np.ndarray, grip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def _observation(self) -> tuple[dict[str, np.ndarray], np.ndarray, np.ndarray]:
        """The observation dict, ball positions (n_balls, 3) and on-court flags."""
        sim = self.sim
        grip = sim.grip_position()
        grip_v, grip_w = sim.grip_velocities()
        pos = sim.positions()
        on = sim.on_court()
        vel = sim.linear_velocities()
        r = self._active_red
        b = self._best_blue(pos, on)
        dt = ACTION_PERIOD_S
        obs = np.zeros(_OBS_SIZE)
        obs[0:3] = grip
        obs[3:6] = grip_v * dt
        obs[6:9] = grip_w * dt
        obs[9:12] = pos[r]
        obs[12:15] = pos[r] - grip
        idx = [r] if b is None else [r, b]
        rot = sim.eulers(idx)
        ang = sim.angular_velocities(idx)
        obs[21:24] = rot[0]
        obs[27:30] = vel[r] * dt
        obs[33:36] = ang[0] * dt
        if b is not None:
            obs[15:18] = pos[b]
            obs[18:21] = pos[b] - grip
            obs[24:27] = rot[1]
            obs[30:33] = vel[b] * dt
            obs[36:39] = ang[1] * dt
        achieved, desired = self._goals(pos, grip)
        out = {"observation": obs, "achieved_goal": achieved.copy(),
               "desired_goal": desired.copy()}
        if self.observe_opponents:
            out["opponents"] = np.where(on[self.sim.blue, None], pos[self.sim.blue],
                                        0.0).ravel()
        return out, pos, on

    # -- touches ----------------------------------------------------------------------
    def _touch_penalty(self, touched: np.ndarray) -> tuple[float, bool, bool]:
        """Penalty of one action's touches; updates the red ball's action count."""
        repeat = False
        if touched[self._active_red]:
            self._red_actions += 1
            repeat = self._red_actions > 1
        others = touched.copy()
        others[self._active_red] = False
        fouls = int(others.sum())
        penalty = REPEAT_TOUCH_PENALTY * (int(repeat) + fouls)
        return float(penalty), repeat, fouls > 0

    # -- placing balls ----------------------------------------------------------------
    def _free_spot(self, region, radius: float, placed: list[tuple[np.ndarray, float]],
                   clearance: float, grip_xy: np.ndarray | None = None) -> np.ndarray:
        """A uniform point of ``region`` clear of ``placed`` balls and the gripper (at
        ``grip_xy``, default its start)."""
        grip_xy = np.asarray(GRIPPER_START[:2] if grip_xy is None else grip_xy)
        for _ in range(2_000):
            xy = region.sample(self.np_random)
            if np.linalg.norm(xy - grip_xy) < _GRIPPER_CLEARANCE_M + radius:
                continue
            if any(np.linalg.norm(xy - p) < radius + r + clearance for p, r in placed):
                continue
            return xy
        raise RuntimeError("no free spot for a ball: the region is too crowded")

    # -- rendering and planners ----------------------------------------------------------
    def render(self) -> np.ndarray | None:
        """The current frame (height, width, 3) uint8 when ``render_mode="rgb_array"``."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None; "
                            "pass render_mode='rgb_array'.")
            return None
        return self.sim.render(self.width, self.height)

    def close(self) -> None:
        """Release the renderer."""
        self.sim.close()

    def snapshot(self) -> tuple[Any, dict[str, Any]]:
        """The whole state (simulator and episode bookkeeping), for planners."""
        return self.sim.snapshot(), self._bookkeeping()

    def restore(self, snapshot: tuple[Any, dict[str, Any]]) -> None:
        """Return to a state from :meth:`snapshot` (of this env or one built alike)."""
        data, book = snapshot
        self.sim.restore(data)
        for k, v in book.items():
            setattr(self, k, copy.copy(v))

    def _bookkeeping(self) -> dict[str, Any]:
        return {"_red_actions": self._red_actions, "_steps": self._steps, "_hold": self._hold,
                "_active_red": self._active_red, "_started": self._started}


class PrecisionBallEnv(PrecisionBallBase):
    """One throw of seed 002's PrecisionBall (the module docstring has every constant).

    Court 1.25 m x 0.90 m (FetchSlide's table); reach x 0.75-1.15 m, y 0.40-1.10 m at
    ball-centre height; red ball spawn x 0.95-1.05 m, y 0.55-0.95 m; jack within reach
    (stage 2) or anywhere on the court less 0.10 m (stages 1, 3); court friction
    ``friction`` and rolling resistance 0.04; actions of 0.05 s, at most 0.05 m each;
    80 actions (4 s) per episode; success within 0.05 m between surfaces, held for two
    actions; -50 per extra action on the red ball or touch of another ball.

    Parameters
    ----------
    stage : int, default 3
        1 reach the red ball, 2 throw it to a jack within reach, 3 to a jack anywhere.
    ball : {"default", "bocce", "boccia"}
        Ball set.
    friction : float, default 0.1
        Court sliding friction, (0, 2].
    rolling_resistance : float, default 0.04
        Court rolling resistance C_rr, (0, 0.2].
    n_opponent : int, default 2
        Blue balls on the court, 0-4.
    modified_reward : bool, default False
        The seed's modified reward (stages 2 and 3): success only when also at least
        as close to the jack as the opponent's best ball.
    our_penalties : bool, default True
        Our foul and out-of-court rules (the module docstring); ``False`` gives the
        seed's reward only (a training-time ablation).
    near_ball_start : float, default 0.0
        Fraction of episodes, [0, 1], whose gripper starts near the red ball (the
        module docstring; a training-time start distribution).
    jack_spread : float, default 1.0
        Stage 3's jack region, [0, 1] of the way from stage 2's to v0's (the module
        docstring; a training-time curriculum). Stages 1-2 take 1.0 only.
    observe_opponents : bool, default False
        Add ``"opponents"`` (3 n_opponent,) to the observation: every blue ball's
        centre (m, x y z per ball, in a fixed order), zeros for a ball off the court.
        The seed's 13 variables show only the blue ball closest to the jack; needs
        n_opponent >= 1.
    time_limit_steps : int, default 80
        Actions before the episode is truncated, 1-10000.
    render_mode : {None, "rgb_array"}
    width, height : int, default 480
        Frame size (pixels), 16-1280.

    Notes
    -----
    ``reset(options=...)`` accepts ``red_xy``, ``jack_xy`` and ``blue_xy``
    ((n_opponent, 2)) to place balls by hand (m); the rest are drawn.
    """

    def __init__(self, stage: int = 3, ball: str = DEFAULT_BALL,
                 friction: float = DEFAULT_FRICTION,
                 rolling_resistance: float = ROLLING_RESISTANCE, n_opponent: int = 2,
                 modified_reward: bool = False, time_limit_steps: int = TIME_LIMIT_STEPS,
                 render_mode: str | None = None, width: int = 480, height: int = 480,
                 observe_opponents: bool = False, our_penalties: bool = True,
                 near_ball_start: float = 0.0, jack_spread: float = 1.0) -> None:
        self.stage = check_stage(stage)
        self.jack_spread = 1.0
        self.set_jack_spread(jack_spread)
        self.near_ball_start = check_float("near_ball_start", near_ball_start,
                                           min_value=0.0, max_value=1.0)
        if not isinstance(our_penalties, (bool, np.bool_)):
            raise InputError(f"our_penalties must be True or False; got {our_penalties!r}.",
                             parameter="our_penalties")
        self.our_penalties = bool(our_penalties)
        n_opponent = check_int("n_opponent", n_opponent, min_value=0, max_value=4)
        if observe_opponents and n_opponent == 0:
            raise InputError("observe_opponents needs opponent balls; got n_opponent=0 "
                             "(set n_opponent to 1-4 or observe_opponents=False).")
        self.modified_reward = bool(modified_reward)
        if self.modified_reward and self.stage == 1:
            raise InputError("modified_reward needs stage 2 or 3 (it compares throws); "
                             "got stage 1.")
        self.time_limit_steps = check_int("time_limit_steps", time_limit_steps,
                                          min_value=1, max_value=10_000)
        config = SceneConfig(ball=ball, friction=friction,
                             rolling_resistance=rolling_resistance, n_red=1, n_blue=n_opponent)
        self.init_kwargs = {"stage": self.stage, "ball": ball, "friction": float(friction),
                            "rolling_resistance": float(rolling_resistance),
                            "n_opponent": n_opponent, "modified_reward": self.modified_reward,
                            "time_limit_steps": self.time_limit_steps,
                            "observe_opponents": bool(observe_opponents),
                            "our_penalties": self.our_penalties,
                            "near_ball_start": self.near_ball_start,
                            "jack_spread": self.jack_spread}
        self._setup(config, render_mode, width, height, observe_opponents)
        radii = self.sim.radii
        red_r = float(radii[self._active_red])
        self.distance_threshold = SURFACE_GAP_THRESHOLD_M + red_r + (
            0.0 if self.stage == 1 else float(radii[0]))

    def set_jack_spread(self, jack_spread: float) -> None:
        """Where the next episodes' jack appears (stage 3): ``jack_spread`` in [0, 1] of
        the way from stage 2's region to v0's."""
        spread = check_float("jack_spread", jack_spread, min_value=0.0, max_value=1.0)
        if spread != 1.0 and self.stage != 3:
            raise InputError(f"jack_spread widens stage 3's jack region; got {spread:g} at "
                             f"stage {self.stage} (use stage 3, or 1.0).",
                             parameter="jack_spread")
        self.jack_spread = spread
        if hasattr(self, "init_kwargs"):
            self.init_kwargs["jack_spread"] = spread  # the settings it plays now

    def _goals(self, pos: np.ndarray, grip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.stage == 1:
            return grip, pos[self._active_red]
        return pos[self._active_red], pos[0]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode: robot at its start pose (or, in a fraction
        ``near_ball_start`` of them, beside the red ball), balls drawn with
        ``self.np_random``."""
        super().reset(seed=seed)
        options = dict(options or {})
        sim = self.sim
        sim.reset()
        radii = sim.radii
        red = self._active_red
        red_xy = self._option_xy(options, "red_xy")
        if red_xy is None:
            red_xy = self._free_spot(RED_SPAWN, radii[red], [], _BALL_CLEARANCE_M)
        grip_xy = None
        if self.near_ball_start > 0.0 and self.np_random.random() < self.near_ball_start:
            grip_xy = self._near_ball_grip(red_xy, float(radii[red]))
            sim.move_gripper(np.array([grip_xy[0], grip_xy[1], COURT_TOP_Z + radii[red]]))
        jack_xy = self._option_xy(options, "jack_xy")
        if jack_xy is None:
            region = (JACK_SPAWN_STAGE2 if self.stage == 2  # toward(..., 1) is v0's exactly
                      else JACK_SPAWN_STAGE2.toward(COURT_SPAWN, self.jack_spread))
            clear = _BALL_CLEARANCE_M if self.stage == 1 else _JACK_CLEARANCE_M
            jack_xy = self._free_spot(region, radii[0], [(red_xy, radii[red])], clear,
                                      grip_xy)
        placed = [(red_xy, radii[red]), (jack_xy, radii[0])]
        blue_xy = options.get("blue_xy")
        if blue_xy is not None:
            blue_xy = np.asarray(blue_xy, dtype=float)
            if blue_xy.shape != (len(sim.blue), 2) or not np.all(np.isfinite(blue_xy)):
                raise InputError(f"options['blue_xy'] must be finite, shape "
                                 f"({len(sim.blue)}, 2); got shape {blue_xy.shape}.")
        for k, i in enumerate(sim.blue):
            xy = blue_xy[k] if blue_xy is not None else self._free_spot(
                COURT_SPAWN, radii[i], placed, _BALL_CLEARANCE_M, grip_xy)
            placed.append((xy, radii[i]))
            sim.place_ball(int(i), xy)
        sim.place_ball(red, red_xy)
        sim.place_ball(0, jack_xy)
        sim.wake()
        logger.debug("stage %d episode: red ball at %s, jack at %s", self.stage, red_xy, jack_xy)
        self._red_actions = 0
        self._steps = 0
        self._hold = 0
        self._started = True
        obs, pos, on = self._observation()
        info = {"is_success": 0.0, "distance": self._surface_gap(obs),
                "opponent_positions": self._opponent_positions(pos, on)}
        return obs, info

    def _near_ball_grip(self, red_xy: np.ndarray, red_radius_m: float) -> np.ndarray:
        """A near-ball start's grip site (x, y), m: in a uniform direction from the red
        ball, drawn again until it lies 1 cm inside the reach (the reach holds at ball
        height within 1 cm; clipped there after 100 draws, for a ``red_xy`` given far
        outside it). Near the reach's edges the directions that point out are the ones
        drawn again, so the distribution is uniform given that it fits."""
        inner = _NEAR_BALL_REACH
        for _ in range(100):
            angle = self.np_random.uniform(0.0, 2.0 * np.pi)
            distance = red_radius_m + _NEAR_BALL_GAP_M + self.np_random.uniform(
                0.0, _NEAR_BALL_SPREAD_M)
            xy = red_xy + distance * np.array([np.cos(angle), np.sin(angle)])
            if inner.contains(xy):
                return xy
        return np.clip(xy, [inner.x[0], inner.y[0]], [inner.x[1], inner.y[1]])

    @staticmethod
    def _option_xy(options: dict[str, Any], key: str) -> np.ndarray | None:
        if options.get(key) is None:
            return None
        xy = np.asarray(options[key], dtype=float)
        if xy.shape != (2,) or not np.all(np.isfinite(xy)):
            raise InputError(f"options[{key!r}] must be 2 finite numbers (m); got {xy!r}.")
        return xy

    def _surface_gap(self, obs: dict[str, np.ndarray]) -> float:
        d = float(np.linalg.norm(obs["achieved_goal"] - obs["desired_goal"]))
        return d - (self.distance_threshold - SURFACE_GAP_THRESHOLD_M)

    def step(self, action):
        """Apply one action (0.05 s); see the module docstring for reward and ends."""
        if not self._started:
            raise RuntimeError("Call reset() before step().")
        a = check_action(action)
        touched = self.sim.act(a * MAX_GRIPPER_STEP_M)
        self._steps += 1
        penalty, repeat, foul = self._touch_penalty(touched)
        if foul and not self.our_penalties:  # keep the seed's repeated-touch -50 only
            penalty = REPEAT_TOUCH_PENALTY * int(repeat)
        obs, pos, on = self._observation()
        opp = self._opponent_positions(pos, on)
        success = bool(self._goal_met(obs["achieved_goal"], obs["desired_goal"], opp))
        self._hold = self._hold + 1 if success else 0
        terminated = self._hold >= HOLD_ACTIONS
        out = not bool(on[0] and on[self._active_red] and on[self.sim.blue].all())
        if out and not terminated and self.our_penalties:
            terminated = True
            penalty -= float(self.time_limit_steps - self._steps)
        truncated = not terminated and self._steps >= self.time_limit_steps
        info = {
            "is_success": float(success), "distance": self._surface_gap(obs),
            "penalty": penalty, "touches": self._red_actions, "repeat_touch": repeat,
            "foul_touch": foul, "out_of_court": out, "opponent_positions": opp,
        }
        reward = (0.0 if success else -1.0) + penalty
        return obs, reward, terminated, truncated, info
