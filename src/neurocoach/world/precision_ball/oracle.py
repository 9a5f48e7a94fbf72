"""Anchors for PrecisionBall: a random policy, the textbook shot, and a physics oracle.

The oracle is what a policy could at best do on the same environment: it sees the
true state, plans a strike with the textbook stopping distance
(:func:`neurocoach.world.precision_ball.physics.launch_speed_for_distance`) and
refines it by simulating candidate strikes on a twin environment restored to the
episode's start (privileged access no policy has), then plays the best one.

The strike (stages 2 and 3): the gripper goes to 3 mm behind the red ball on the line
from the jack through the ball, at the ball's centre height (up to 12 mm higher where
the gripper's wide palm would otherwise land on the ball), waits until it is still, gives
one action of size ``s`` along the line, stops, backs off and lifts away. From rest at
3 mm the ball leaves at about ``0.87 s`` m/s (:data:`GRIPPER_GAIN_MPS`, measured), so
the launch speed rises monotonically with ``s``; a secant search on ``s`` (bracketed,
up to 8 simulated strikes) aims the ball's stop point 0.02 m past the point where it
would touch the jack (so it reaches the jack), and the aim is turned by the lateral
miss of each try. When that fails (an opponent's ball in the way, mostly) a grid of 72
aims and strengths looks for a carom or a cut, and 8 more tries refine its closest
miss. Stage 1: the gripper goes to 0.02 m from the red ball's surface and waits.

A move goes over the balls (up 0.20 m above the court, across, down) when any ball on
the court lies within 0.035 m of its straight path (surfaces). The red ball itself is
always that close to the spot 3 mm behind it, so every strike is approached from
above, and the strikes the study clones all take that path.

Why past the jack and not short of it: success is the 0.05 m gap held at the end of
two consecutive actions, so a ball that comes to the jack below about 1 m/s (0.05 m
per action) wins as it arrives, and one that stops short loses. Replaying winning
strikes with their size scaled (25 clear stage-3 starts, one-off script): aimed
0.02 m short, x0.90 won 0.44 of them, x0.95 0.92 and x1.05 to x1.4 all; aimed
0.02 m past, x0.90 won 0.88 and x0.95 to x1.2 all. A clone that strikes a few percent
soft keeps its wins.

The third anchor, the *textbook shot* (``max_rollouts=0``), is the oracle's first guess
played without simulating anything: straight at the jack, sized by the textbook
stopping distance. It tells how much of the task the physics alone solves, and so how
much a learnt policy adds.

Measured with ``measure_anchors(n_episodes=100, seed=0)`` on the default court
(stages 1, 2, 3): random policy 12 %, 0 %, 0 %; textbook shot 100 %, 97 %, 81 %;
oracle 100 %, 99 %, 95 %.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from neurocoach._validate import check_int
from neurocoach.world.precision_ball.env import PrecisionBallEnv
from neurocoach.world.precision_ball.physics import (
    MAX_GRIPPER_STEP_M,
    launch_speed_for_distance,
)
from neurocoach.world.precision_ball.scene import COURT_TOP_Z

logger = logging.getLogger(__name__)

__all__ = ["AnchorResult", "GRIPPER_GAIN_MPS", "PhysicsOracle", "measure_anchors",
           "run_random_policy", "strike_plan", "textbook_size"]

#: Launch speed (m/s) per unit action for a strike from rest 3 mm behind the ball.
GRIPPER_GAIN_MPS = 0.87
#: Gap (m) between the fingers and the ball before the strike.
_STRIKE_GAP_M = 0.003
#: Half extents (m) of the closed fingers in the horizontal plane (world x, y): the
#: finger boxes' 0.0135 half thickness, and two 0.007 boxes 0.0079 off the centre.
_FINGER_HALF_XY = np.array([0.0135, 0.0149])
#: The palm (gripper link) above the fingers, relative to the grip site: its
#: horizontal reach along +x, -x and +-y (m) and the height of its underside (m).
_PALM_REACH = {"+x": 0.050, "-x": 0.030, "y": 0.063}
_PALM_BOTTOM_M = 0.051
#: Highest strike above the ball's centre (m): the fingers end 0.0185 m below the
#: site, and a face that meets the ball near its bottom edge presses it into the court.
_MAX_STRIKE_RISE_M = 0.012
#: Surface gap (m) to the jack at which the strike aims the ball's stop point; negative
#: is past the point of touching it (see the module docstring).
_AIM_GAP_M = -0.02
#: Grip site height (m) above the court for moving over the balls.
_OVER_HEIGHT_M = 0.20
#: Position tolerance (m) and speed (m/s) for a move to count as done.
_MOVE_TOL_M = 0.002
_STILL_MPS = 0.02
#: Most actions any one move may take.
_MOVE_STEPS = 25
#: Simulated strikes of the secant search before the grid of aims and strengths.
_SECANT_TRIES = 8
_GRID_ANGLES = tuple(np.round(np.concatenate([[d, -d] for d in np.arange(0.1, 0.61, 0.1)]), 2))
_GRID_SCALES = (0.3, 0.45, 0.6, 0.75, 0.9, 1.0)


def _finger_reach(u: np.ndarray) -> float:
    """How far (m) the closed fingers reach from the grip site along unit vector ``u``."""
    return float(_FINGER_HALF_XY @ np.abs(u))


def _strike_rise(u: np.ndarray, radius: float) -> float:
    """How far (m) above the ball's centre to strike along ``u`` so the palm clears it.

    The palm leads the fingers by ``lead`` along ``u``; the ball's surface there is
    ``sqrt(R^2 - (R - lead)^2)`` above its centre and must stay under the palm.
    """
    palm = (_PALM_REACH["+x"] if u[0] > 0 else _PALM_REACH["-x"]) * abs(u[0]) \
        + _PALM_REACH["y"] * abs(u[1])
    lead = min(max(palm - _finger_reach(u), 0.0), radius)
    top = math.sqrt(max(radius**2 - (radius - lead) ** 2, 0.0))
    return float(np.clip(top - _PALM_BOTTOM_M, 0.0, _MAX_STRIKE_RISE_M))


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else np.array([1.0, 0.0])


@dataclass
class _Plan:
    """A scripted strike (or reach) played as a small state machine on an env."""

    waypoints: list[np.ndarray]
    strike: np.ndarray | None  # (3,) action, None for a reach
    phase: int = 0
    moves: int = 0
    after: int = 0
    struck: bool = False

    def action(self, env: PrecisionBallEnv) -> np.ndarray:
        """The next action (3,) on ``env``, from its gripper's true state."""
        return self.act(env.sim.grip_position(), env.sim.grip_velocities()[0])

    def act(self, grip_m: np.ndarray, grip_velocity_mps: np.ndarray) -> np.ndarray:
        """The next action (3,) given the grip site's position (3,) and velocity (3,)."""
        if self.phase < len(self.waypoints):
            target = self.waypoints[self.phase]
            delta = target - grip_m
            still = np.linalg.norm(grip_velocity_mps) < _STILL_MPS
            if (np.linalg.norm(delta) < _MOVE_TOL_M and still) or self.moves >= _MOVE_STEPS:
                self.phase += 1
                self.moves = 0
                return self.act(grip_m, grip_velocity_mps)
            self.moves += 1
            return np.clip(delta / MAX_GRIPPER_STEP_M, -1.0, 1.0)
        if self.strike is None:
            return np.zeros(3)
        if not self.struck:
            self.struck = True
            return self.strike.copy()
        self.after += 1
        back = -self.strike[:2] / max(np.linalg.norm(self.strike[:2]), 1e-9)
        if self.after == 2:
            return np.array([back[0], back[1], 0.0])
        if self.after in (3, 4):
            return np.array([0.0, 0.0, 1.0])
        return np.zeros(3)


def _waypoints(grip_m: np.ndarray, balls_m: np.ndarray, ball_radii_m: np.ndarray,
               end_xy: np.ndarray, z: float) -> list[np.ndarray]:
    """Straight to ``(end_xy, z)``, or over the balls when one lies near the straight path.

    ``balls_m`` (k, 3) are the balls on the court (their radii (k,)); a ball whose surface
    comes within 0.035 m of the path from the grip site (3,) sends the move up 0.20 m,
    across and down.
    """
    a, b = grip_m[:2], np.asarray(end_xy, dtype=float)
    seg = b - a
    t = np.clip(((balls_m[:, :2] - a) @ seg) / max(seg @ seg, 1e-12), 0.0, 1.0)
    closest = a + t[:, None] * seg
    clear = np.linalg.norm(balls_m[:, :2] - closest, axis=1) - ball_radii_m
    end = np.array([b[0], b[1], z])
    if not bool(np.any(clear < _FINGER_HALF_XY.max() + 0.02)):
        return [end]
    high = COURT_TOP_Z + _OVER_HEIGHT_M
    return [np.array([a[0], a[1], high]), np.array([b[0], b[1], high]), end]


def strike_plan(grip_m: np.ndarray, red_m: np.ndarray, jack_m: np.ndarray,
                red_radius_m: float, balls_m: np.ndarray, ball_radii_m: np.ndarray,
                angle_rad: float, size: float) -> _Plan:
    """The scripted stroke: strike the red ball ``angle_rad`` off the line to the jack.

    Everything it needs is in a policy's observation, so the oracle and a learnt policy
    (:class:`neurocoach.experiments.seed002.shot.ShotPolicy`) play the same stroke.

    Parameters
    ----------
    grip_m, red_m, jack_m : ndarray, shape (3,)
        Grip site, red ball and jack centres (m).
    red_radius_m : float
    balls_m : ndarray, shape (k, 3)
        Balls on the court the gripper must not sweep through, the red one included.
    ball_radii_m : ndarray, shape (k,)
    angle_rad : float
        Turn of the strike from the line red ball -> jack (counter-clockwise).
    size : float
        The strike action's length, (0, 1]: launch speed about ``0.87 * size`` m/s.

    Returns
    -------
    _Plan
        Its ``act(grip_m, grip_velocity_mps)`` gives each step's action.
    """
    red_m = np.asarray(red_m, dtype=float)
    u0 = _unit(np.asarray(jack_m, dtype=float)[:2] - red_m[:2])
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    u = np.array([c * u0[0] - s * u0[1], s * u0[0] + c * u0[1]])
    r = float(red_radius_m)
    pre = red_m[:2] - u * (r + _finger_reach(u) + _STRIKE_GAP_M)
    z = COURT_TOP_Z + r + _strike_rise(u, r)
    return _Plan(_waypoints(np.asarray(grip_m, dtype=float), np.asarray(balls_m, dtype=float),
                            np.asarray(ball_radii_m, dtype=float), pre, z),
                 np.array([u[0] * size, u[1] * size, 0.0]))


def _aim_point(red_xy: np.ndarray, jack_xy: np.ndarray, red_radius_m: float,
               jack_radius_m: float) -> np.ndarray:
    """Where (x, y) the strike aims the red ball's stop: 0.02 m past touching the jack."""
    red, jack = np.asarray(red_xy, dtype=float)[:2], np.asarray(jack_xy, dtype=float)[:2]
    return jack - _unit(jack - red) * (red_radius_m + jack_radius_m + _AIM_GAP_M)


def textbook_size(red_xy: np.ndarray, jack_xy: np.ndarray, red_radius_m: float,
                  jack_radius_m: float, friction: float, rolling_resistance: float) -> float:
    """The strike size that the textbook stopping distance gives (the oracle's first guess).

    The stop point is aimed 0.02 m past touching the jack (:data:`_AIM_GAP_M`); the
    launch speed for that distance over :data:`GRIPPER_GAIN_MPS`, within [0.05, 1].
    """
    red = np.asarray(red_xy, dtype=float)[:2]
    aim = _aim_point(red, jack_xy, red_radius_m, jack_radius_m)
    v0 = launch_speed_for_distance(float(np.linalg.norm(aim - red)), friction,
                                   rolling_resistance)
    return float(np.clip(v0 / GRIPPER_GAIN_MPS, 0.05, 1.0))


class PhysicsOracle:
    """Scripted player of :class:`PrecisionBallEnv` that plans from the physics.

    Parameters
    ----------
    env : PrecisionBallEnv
        The environment to play (unwrapped or wrapped).
    max_rollouts : int, default 90
        Simulated strikes per episode, 0-200: up to 8 for the secant search, then a
        grid of aims (+-0.1 to +-0.6 rad) and strengths (72) and 8 around its
        closest miss when the straight shot fails. 0 simulates nothing and plays the
        first guess: the *textbook shot*, straight at the jack with the size the
        textbook stopping distance gives (an anchor: what physics does without a
        simulator and without learning).
    """

    def __init__(self, env: Any, max_rollouts: int = 90) -> None:
        self.env: PrecisionBallEnv = env.unwrapped
        self.max_rollouts = check_int("max_rollouts", max_rollouts, min_value=0, max_value=200)
        self._twin = PrecisionBallEnv(**self.env.init_kwargs)
        self.rollouts_used = 0
        self.last_shot: tuple[float, float] | None = None

    # -- plans --------------------------------------------------------------------------
    def _strike_plan(self, env: PrecisionBallEnv, angle: float, scale: float) -> _Plan:
        sim = env.sim
        on = sim.on_court()
        pos, red = sim.positions(), env._active_red
        return strike_plan(sim.grip_position(), pos[red], pos[0], float(sim.radii[red]),
                           pos[on], sim.radii[on], angle, scale)

    def _reach_plan(self, env: PrecisionBallEnv) -> _Plan:
        sim = env.sim
        red = env._active_red
        pos = sim.positions()
        r = sim.radii[red]
        u = _unit(pos[red, :2] - sim.grip_position()[:2])
        end = pos[red, :2] - u * (r + _finger_reach(u) + 0.02)
        on = sim.on_court()
        return _Plan(_waypoints(sim.grip_position(), pos[on], sim.radii[on], end,
                                COURT_TOP_Z + r), None)

    # -- search -------------------------------------------------------------------------
    def _rollout(self, snap, angle: float, scale: float) -> tuple[bool, np.ndarray, float]:
        """Simulate a strike from ``snap``: success, the red ball's end, its end gap (m)."""
        twin = self._twin
        twin.restore(snap)
        plan = self._strike_plan(twin, angle, scale)
        red = twin._active_red
        while True:
            _, _, term, trunc, info = twin.step(plan.action(twin))
            done = term or trunc
            if done or (plan.struck and plan.after > 4 and twin._hold == 0
                        and twin.sim.at_rest()):
                ok = bool(info["is_success"]) and term
                return ok, twin.sim.positions()[red].copy(), float(info["distance"])

    def _search(self) -> tuple[float, float]:
        env = self.env
        snap = env.snapshot()
        sim = env.sim
        red = env._active_red
        pos = sim.positions()
        u0 = _unit(pos[0, :2] - pos[red, :2])
        aim = _aim_point(pos[red], pos[0], float(sim.radii[red]), float(sim.radii[0]))
        dist = float(np.linalg.norm(aim - pos[red, :2]))
        cfg = env.init_kwargs
        scale = textbook_size(pos[red], pos[0], float(sim.radii[red]), float(sim.radii[0]),
                              cfg["friction"], cfg["rolling_resistance"])
        angle, lo, hi = 0.0, None, None
        best = (math.inf, angle, scale)
        self.rollouts_used = 0
        budget = min(_SECANT_TRIES, self.max_rollouts)
        while self.rollouts_used < budget:
            self.rollouts_used += 1
            ok, end, _ = self._rollout(snap, angle, scale)
            if ok:
                return angle, scale
            err = end[:2] - aim
            along = float(err @ u0)
            across = float(err @ np.array([-u0[1], u0[0]]))
            miss = math.hypot(along, across)
            if miss < best[0]:
                best = (miss, angle, scale)
            if along < 0:
                lo = (scale, along)
            else:
                hi = (scale, along)
            if lo and hi:
                scale = lo[0] + (hi[0] - lo[0]) * (-lo[1]) / (hi[1] - lo[1])
            else:
                factor = math.sqrt(dist / max(dist + along, 0.02))
                scale = scale * float(np.clip(factor, 0.6, 1.6))
            scale = float(np.clip(scale, 0.02, 1.0))
            travelled = max(float(np.linalg.norm(end[:2] - pos[red, :2])), 0.05)
            angle -= math.atan2(across, travelled)
        # The straight shot failed (a ball in the way, the jack out of range): try
        # caroms and cuts on a grid of aims and strengths, then around the closest.
        centre = best[1]
        closest = (math.inf, best[1], best[2])
        candidates = [(centre + da, sc) for da in _GRID_ANGLES for sc in _GRID_SCALES]
        refined = False
        while candidates:
            if self.rollouts_used >= self.max_rollouts:
                break
            a_try, s_try = candidates.pop(0)
            self.rollouts_used += 1
            ok, _, gap = self._rollout(snap, a_try, s_try)
            if ok:
                return a_try, s_try
            if gap < closest[0]:
                closest = (gap, a_try, s_try)
            if not candidates and not refined:
                refined = True
                candidates = [(closest[1] + da, float(np.clip(closest[2] + ds, 0.02, 1.0)))
                              for da in (-0.05, 0.0, 0.05) for ds in (-0.05, 0.0, 0.05)
                              if (da, ds) != (0.0, 0.0)]
        return best[1], best[2]

    # -- playing ------------------------------------------------------------------------
    def plan(self) -> _Plan:
        """The plan for the episode the env has just been reset to.

        Returns an object whose ``action(env) -> (3,)`` gives each step's action: a reach
        at stage 1, otherwise the strike found by simulating from the current state,
        whose aim (rad off the line to the jack) and size are kept in ``last_shot``
        (None at stage 1).
        """
        env = self.env
        self.rollouts_used = 0
        self.last_shot = None
        if env.stage == 1:
            return self._reach_plan(env)
        angle, scale = self._search()
        self.last_shot = (float(angle), float(scale))
        logger.debug("oracle strike: aim %+.3f rad, size %.3f after %d simulated strikes",
                     angle, scale, self.rollouts_used)
        return self._strike_plan(env, angle, scale)

    def play(self, seed: int | None = None, options: dict[str, Any] | None = None
             ) -> dict[str, Any]:
        """Play one episode from ``reset(seed, options)``; return its outcome.

        Returns
        -------
        dict
            ``success`` (bool), ``return`` (sum of rewards), ``steps`` (int),
            ``rollouts`` (simulated strikes used).
        """
        env = self.env
        env.reset(seed=seed, options=options)
        plan = self.plan()
        total, steps, info = 0.0, 0, {}
        while True:
            _, reward, term, trunc, info = env.step(plan.action(env))
            total += reward
            steps += 1
            if term or trunc:
                break
        return {"success": bool(info["is_success"]) and term, "return": total,
                "steps": steps, "rollouts": self.rollouts_used}


def run_random_policy(env: Any, n_episodes: int, seed: int) -> list[dict[str, Any]]:
    """Play ``n_episodes`` with uniform random actions (seeded); one outcome dict each."""
    env = env.unwrapped
    env.action_space.seed(seed)
    out = []
    for k in range(n_episodes):
        env.reset(seed=seed + k)
        total, steps = 0.0, 0
        while True:
            _, reward, term, trunc, info = env.step(env.action_space.sample())
            total += reward
            steps += 1
            if term or trunc:
                break
        out.append({"success": bool(info["is_success"]) and term, "return": total,
                    "steps": steps})
    return out


@dataclass(frozen=True)
class AnchorResult:
    """Success rates of the two anchors on one environment configuration.

    Attributes
    ----------
    config : dict
        The env's keyword arguments.
    n_episodes : int
    random_success, textbook_success, oracle_success : float
        Fractions of episodes that ended in success: uniform random actions, the
        textbook shot (``PhysicsOracle(max_rollouts=0)``) and the oracle.
    random_return, textbook_return, oracle_return : float
        Mean episode returns.
    """

    config: dict[str, Any]
    n_episodes: int
    random_success: float
    oracle_success: float
    random_return: float
    oracle_return: float
    textbook_success: float
    textbook_return: float


def measure_anchors(n_episodes: int = 50, seed: int = 0, max_rollouts: int = 90,
                    **env_kwargs: Any) -> AnchorResult:
    """Random-policy, textbook-shot and oracle success on ``PrecisionBallEnv(**env_kwargs)``.

    All three play the same ``n_episodes`` starts (``reset(seed=seed + k)``).
    """
    n_episodes = check_int("n_episodes", n_episodes, min_value=1, max_value=100_000)
    env = PrecisionBallEnv(**env_kwargs)
    rand = run_random_policy(env, n_episodes, seed)
    textbook = PhysicsOracle(env, max_rollouts=0)
    book = [textbook.play(seed=seed + k) for k in range(n_episodes)]
    oracle = PhysicsOracle(env, max_rollouts=max_rollouts)
    orc = [oracle.play(seed=seed + k) for k in range(n_episodes)]
    env.close()

    def mean(rows: list[dict[str, Any]], key: str) -> float:
        return float(np.mean([r[key] for r in rows]))

    return AnchorResult(
        config=dict(env.init_kwargs), n_episodes=n_episodes,
        random_success=mean(rand, "success"), oracle_success=mean(orc, "success"),
        random_return=mean(rand, "return"), oracle_return=mean(orc, "return"),
        textbook_success=mean(book, "success"), textbook_return=mean(book, "return"),
    )
