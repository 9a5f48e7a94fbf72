"""The whole game, ``neurocoach/PrecisionBallGame-v0``: four balls a side, bocce scoring.

One episode is one *end* of bocce on the PrecisionBall court (every constant as in
:mod:`neurocoach.world.precision_ball.env`): the jack is placed anywhere on the court,
then the robot (red) and a scripted opponent (blue) play four balls each. The robot
throws first; after that the side *not* holding the point (whose best ball is farther
from the jack) throws next, a side out of balls passes, and on a tie or with no ball
on the court the side that threw last throws again. The opponent's throws happen
inside :meth:`PrecisionBallGameEnv.step`, between the robot's throws.

A robot throw is the stage-3 task with the board as it stands: the next red ball
appears in the red spawn region (anywhere within reach if earlier balls crowd it)
and the robot returns to its start pose; the throw
ends when, after the robot has acted on its ball, every ball is at rest (or after
80 actions). In the action that ends a throw the opponent's replies are played
too (until the robot's turn comes back), so the observation and reward of that step
show whether the throw held; the next action starts the next throw (the next red
ball is placed and the robot returns to its start pose first). After the robot's
last throw the opponent's remaining balls are played in that same action and the
episode terminates with the score in ``info["score"]``.

Scoring (:func:`bocce_score`): the side whose ball is closest to the jack scores a
point for each of its balls closer than the opponent's closest ball; balls off the
court do not count (a ball leaving the court is dead and is put aside). If the jack
leaves the court the end is void: the episode terminates with no score.

Reward (``modified_reward=True``, the default): the seed's modified reward, 0 when the
robot's ball in play is within the 0.05 m threshold of the jack *and* at least as
close as the opponent's best ball, else -1; plus the stage env's -50 penalties for
a second action on the ball in play and for touching any other ball. With
``modified_reward=False`` the opponent is ignored (the stage-3 reward).

The scripted opponent (:class:`ScriptedOpponent`) plays from the far end of the court
(the robot's arm takes up the near end): it starts its ball rolling towards the
jack at the speed the textbook rolling model gives for stopping 0.02 m short of it,
with Gaussian speed (10 % by default) and aim (0.05 rad) errors.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.world.precision_ball.env import (
    PrecisionBallBase,
    check_action,
)
from neurocoach.world.precision_ball.physics import (
    DEFAULT_BALL,
    DEFAULT_FRICTION,
    MAX_GRIPPER_STEP_M,
    ROLLING_RESISTANCE,
    SUBSTEPS_PER_ACTION,
    SURFACE_GAP_THRESHOLD_M,
    TIME_LIMIT_STEPS,
    rolling_deceleration,
)
from neurocoach.world.precision_ball.scene import (
    COURT_SPAWN,
    COURT_X,
    REACH,
    RED_SPAWN,
    SceneConfig,
)

logger = logging.getLogger(__name__)

__all__ = ["BALLS_PER_SIDE", "PrecisionBallGameEnv", "ScriptedOpponent", "bocce_score"]

#: Balls each side plays in one end (bocce and boccia rules give 4 in singles).
BALLS_PER_SIDE = 4
#: Actions the opponent's ball is given to come to rest (8 s).
_OPPONENT_SETTLE_STEPS = 160
#: Speed (m/s) below which every ball counts as at rest.
_REST_MPS = 0.005
#: Clearance (m) between ball surfaces when a ball is put on the court.
_CLEARANCE_M = 0.02


def bocce_score(red_distances: np.ndarray, blue_distances: np.ndarray) -> tuple[int, int]:
    """Points of red and blue: the side closest to the jack scores each of its balls
    closer than the other side's closest ball.

    Parameters
    ----------
    red_distances, blue_distances : array_like
        Distances (m) to the jack of each side's balls on the court.

    Returns
    -------
    (int, int)
        Red's and blue's points; one of them is 0. A tie for closest scores nothing.
    """
    red = np.asarray(red_distances, dtype=float).ravel()
    blue = np.asarray(blue_distances, dtype=float).ravel()
    best_red = red.min() if red.size else math.inf
    best_blue = blue.min() if blue.size else math.inf
    if best_red < best_blue:
        return int(np.sum(red < best_blue)), 0
    if best_blue < best_red:
        return 0, int(np.sum(blue < best_red))
    return 0, 0


@dataclass(frozen=True)
class ScriptedOpponent:
    """A scripted bocce player rolling its balls from the far end of the court.

    Parameters
    ----------
    speed_noise : float, default 0.10
        Standard deviation of the relative launch-speed error, [0, 1].
    aim_noise_rad : float, default 0.05
        Standard deviation of the aim error (rad), [0, 1].
    """

    speed_noise: float = 0.10
    aim_noise_rad: float = 0.05

    def __post_init__(self) -> None:
        check_float("speed_noise", self.speed_noise, min_value=0.0, max_value=1.0)
        check_float("aim_noise_rad", self.aim_noise_rad, min_value=0.0, max_value=1.0)

    def plan(self, jack_xy: np.ndarray, start_xy: np.ndarray, gap_m: float,
             rolling_resistance: float, rng: np.random.Generator) -> np.ndarray:
        """Launch velocity (m/s, (2,)) for a ball rolling from ``start_xy`` to stop
        ``gap_m`` (centre to centre) short of the jack, with this player's errors."""
        to_jack = np.asarray(jack_xy, dtype=float) - np.asarray(start_xy, dtype=float)
        dist = max(float(np.linalg.norm(to_jack)) - gap_m, 0.0)
        speed = math.sqrt(2.0 * rolling_deceleration(rolling_resistance) * dist)
        speed *= max(1.0 + self.speed_noise * rng.standard_normal(), 0.0)
        angle = math.atan2(to_jack[1], to_jack[0]) + self.aim_noise_rad * rng.standard_normal()
        return speed * np.array([math.cos(angle), math.sin(angle)])


class PrecisionBallGameEnv(PrecisionBallBase):
    """Four-balls-a-side PrecisionBall against a scripted opponent (see the module docstring).

    Parameters
    ----------
    ball : {"default", "bocce", "boccia"}
    friction : float, default 0.1
        Court sliding friction, (0, 2].
    rolling_resistance : float, default 0.04
        Court rolling resistance C_rr, (0, 0.2].
    opponent : ScriptedOpponent, optional
        The blue side (default ``ScriptedOpponent()``).
    modified_reward : bool, default True
        The seed's modified reward (beat the opponent's best ball too).
    throw_time_limit : int, default 80
        Actions one robot throw may take, 1-10000.
    render_mode : {None, "rgb_array"}
    width, height : int, default 480
    observe_opponents : bool, default False
        Add ``opponents`` to the observation, as
        :class:`~neurocoach.world.precision_ball.env.PrecisionBallEnv` does: the four
        blue balls' centres, flat (12,), zeros for a ball not on the court (not yet
        played, or put aside). The seed's variables show only the one closest to the
        jack.
    """

    def __init__(self, ball: str = DEFAULT_BALL, friction: float = DEFAULT_FRICTION,
                 rolling_resistance: float = ROLLING_RESISTANCE,
                 opponent: ScriptedOpponent | None = None, modified_reward: bool = True,
                 throw_time_limit: int = TIME_LIMIT_STEPS, render_mode: str | None = None,
                 width: int = 480, height: int = 480, observe_opponents: bool = False) -> None:
        if opponent is not None and not isinstance(opponent, ScriptedOpponent):
            raise InputError(f"opponent must be a ScriptedOpponent; got {type(opponent).__name__}.")
        self.opponent = opponent or ScriptedOpponent()
        self.modified_reward = bool(modified_reward)
        self.throw_time_limit = check_int("throw_time_limit", throw_time_limit, min_value=1,
                                          max_value=10_000)
        config = SceneConfig(ball=ball, friction=friction, rolling_resistance=rolling_resistance,
                             n_red=BALLS_PER_SIDE, n_blue=BALLS_PER_SIDE)
        self.init_kwargs = {"ball": ball, "friction": float(friction),
                            "rolling_resistance": float(rolling_resistance),
                            "opponent": self.opponent, "modified_reward": self.modified_reward,
                            "throw_time_limit": self.throw_time_limit,
                            "observe_opponents": bool(observe_opponents)}
        self._setup(config, render_mode, width, height, observe_opponents)
        radii = self.sim.radii
        self.distance_threshold = SURFACE_GAP_THRESHOLD_M + float(radii[self.sim.red[0]] + radii[0])
        self._in_play = np.zeros(self.sim.n_balls, dtype=bool)
        self._left = {"red": 0, "blue": 0}
        self._last_side = "red"
        self._throw_over = False
        self._over = False
        self._void = False
        self._steps_in_throw = 0

    # -- board ------------------------------------------------------------------------
    def _goals(self, pos: np.ndarray, grip: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return pos[self._active_red], pos[0]

    def _placed(self) -> list[tuple[np.ndarray, float]]:
        pos = self.sim.positions()
        return [(pos[i, :2].copy(), float(self.sim.radii[i]))
                for i in np.flatnonzero(self._in_play)]

    def _distances(self, side: str) -> np.ndarray:
        idx = self.sim.red if side == "red" else self.sim.blue
        idx = idx[self._in_play[idx]]
        pos = self.sim.positions()
        return np.linalg.norm(pos[idx] - pos[0], axis=1)

    def score(self) -> tuple[int, int]:
        """Red's and blue's points with the balls as they lie now."""
        return bocce_score(self._distances("red"), self._distances("blue"))

    def _retire_balls_off_court(self) -> bool:
        """Put aside balls in play that left the court; True if the jack left it."""
        on = self.sim.on_court()
        gone = self._in_play & ~on
        if gone[0]:
            return True
        if gone.any():
            for i in np.flatnonzero(gone):
                self.sim.park_ball(int(i))
                self._in_play[i] = False
            self.sim.wake()
        return False

    def _next_side(self) -> str | None:
        if self._left["red"] == 0 and self._left["blue"] == 0:
            return None
        if self._left["red"] == 0:
            return "blue"
        if self._left["blue"] == 0:
            return "red"
        red, blue = self._distances("red"), self._distances("blue")
        best_red = red.min() if red.size else math.inf
        best_blue = blue.min() if blue.size else math.inf
        if best_red == best_blue:
            return self._last_side
        return "blue" if best_red < best_blue else "red"

    def _opponent_throw(self) -> bool:
        """Play one blue ball to rest; True if the jack left the court."""
        sim = self.sim
        i = int(sim.blue[BALLS_PER_SIDE - self._left["blue"]])
        self._left["blue"] -= 1
        self._last_side = "blue"
        sim.reset_robot()
        jack = sim.positions()[0, :2]
        r = float(sim.radii[i])
        start = np.array([COURT_X[1] - r - 0.05, 0.0])
        placed = self._placed()
        for _ in range(1000):
            start[1] = np.clip(jack[1] + self.np_random.uniform(-0.2, 0.2), *COURT_SPAWN.y)
            if all(np.linalg.norm(start - p) >= r + q + _CLEARANCE_M for p, q in placed):
                break
        gap = r + float(sim.radii[0]) + _CLEARANCE_M
        velocity = self.opponent.plan(jack, start, gap, self.init_kwargs["rolling_resistance"],
                                      self.np_random)
        sim.launch_ball(i, start, velocity)
        sim.wake()
        logger.debug("opponent rolls %s from %s at %s m/s", sim.ball_names[i], start, velocity)
        self._in_play[i] = True
        for _ in range(_OPPONENT_SETTLE_STEPS):
            sim.data.mocap_pos[0] = sim.data.xpos[sim._gripper_body]
            sim.advance(SUBSTEPS_PER_ACTION)
            if sim.at_rest(_REST_MPS):
                break
        return self._retire_balls_off_court()

    def _start_robot_throw(self) -> None:
        sim = self.sim
        i = int(sim.red[BALLS_PER_SIDE - self._left["red"]])
        self._left["red"] -= 1
        self._last_side = "red"
        sim.reset_robot()
        try:
            xy = self._free_spot(RED_SPAWN, float(sim.radii[i]), self._placed(), _CLEARANCE_M)
        except RuntimeError:  # earlier balls left lying in the spawn region
            xy = self._free_spot(REACH, float(sim.radii[i]), self._placed(), _CLEARANCE_M)
        sim.place_ball(i, xy)
        sim.wake()
        self._in_play[i] = True
        self._active_red = i
        self._red_actions = 0
        self._steps_in_throw = 0
        self._hold = 0
        self._throw_over = False

    def _replies(self) -> bool:
        """Opponent throws while it is not the robot's turn; True if the end is void."""
        while self._next_side() == "blue":
            if self._opponent_throw():
                return True
        return False

    # -- Gymnasium API ------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an end: jack anywhere on the court, all balls in hand, the robot to throw.

        ``options`` may give a board to start from (m): ``jack_xy`` (2,), and the balls
        already played, ``red_xy`` (k, 2) with k <= 3 and ``blue_xy`` (m, 2) with
        m <= 4; the robot throws next.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        sim = self.sim
        sim.reset()
        self._in_play[:] = False
        jack_xy = self._board_option(options, "jack_xy", 1, 1)
        jack_xy = jack_xy[0] if len(jack_xy) else self._free_spot(
            COURT_SPAWN, float(sim.radii[0]), [], _CLEARANCE_M)
        sim.place_ball(0, jack_xy)
        self._in_play[0] = True
        red_xy = self._board_option(options, "red_xy", 0, BALLS_PER_SIDE - 1)
        blue_xy = self._board_option(options, "blue_xy", 0, BALLS_PER_SIDE)
        for idx, xys in ((sim.red, red_xy), (sim.blue, blue_xy)):
            for k, xy in enumerate(xys):
                sim.place_ball(int(idx[k]), xy)
                self._in_play[idx[k]] = True
        self._left = {"red": BALLS_PER_SIDE - len(red_xy), "blue": BALLS_PER_SIDE - len(blue_xy)}
        self._void = False
        self._over = False
        self._steps = 0
        self._start_robot_throw()
        self._started = True
        obs, pos, on = self._observation()
        return obs, self._info(pos, on, success=False)

    @staticmethod
    def _board_option(options: dict[str, Any], key: str, lo: int, hi: int) -> np.ndarray:
        if options.get(key) is None:
            return np.zeros((0, 2))
        xy = np.asarray(options[key], dtype=float).reshape(-1, 2) if np.size(
            options[key]) % 2 == 0 else np.asarray(options[key], dtype=float)
        if xy.ndim != 2 or xy.shape[1] != 2 or not lo <= len(xy) <= hi or not np.all(
                np.isfinite(xy)):
            raise InputError(f"options[{key!r}] must be finite (x, y) pairs (m), "
                             f"{lo}-{hi} of them; got {np.asarray(options[key])!r}.")
        return xy

    def _info(self, pos: np.ndarray, on: np.ndarray, success: bool, **extra: Any) -> dict:
        red, blue = self.score() if not self._void else (0, 0)
        info = {"is_success": float(success),
                "opponent_positions": self._opponent_positions(pos, on),
                "balls_left": dict(self._left), "score": {"red": red, "blue": blue},
                "penalty": 0.0}
        info.update(extra)
        return info

    def step(self, action):
        """One robot action; see the module docstring for throws, replies and the end."""
        if not self._started:
            raise RuntimeError("Call reset() before step().")
        if self._over:
            raise RuntimeError("The end is over; call reset().")
        a = check_action(action)
        if self._throw_over:
            self._start_robot_throw()
        touched = self.sim.act(a * MAX_GRIPPER_STEP_M)
        self._steps += 1
        self._steps_in_throw += 1
        penalty, repeat, foul = self._touch_penalty(touched)
        void = self._retire_balls_off_court()
        throw_over = void or self._steps_in_throw >= self.throw_time_limit or (
            self._red_actions >= 1 and self.sim.at_rest(_REST_MPS))
        if throw_over and not void:
            void = self._finish() if self._left["red"] == 0 else self._replies()
        self._void = void
        terminated = void or (throw_over and self._left["red"] == 0)
        self._over = terminated
        self._throw_over = throw_over and not terminated
        obs, pos, on = self._observation()
        opp = self._opponent_positions(pos, on)
        success = bool(self._goal_met(obs["achieved_goal"], obs["desired_goal"], opp))
        info = self._info(pos, on, success, penalty=penalty, touches=self._red_actions,
                          repeat_touch=repeat, foul_touch=foul, throw_over=throw_over,
                          void=void)
        reward = (0.0 if success else -1.0) + penalty
        return obs, reward, terminated, False, info

    def _finish(self) -> bool:
        """Play the opponent's remaining balls; True if the end became void."""
        while self._left["blue"] > 0:
            if self._opponent_throw():
                return True
        return False

    def _bookkeeping(self) -> dict[str, Any]:
        book = super()._bookkeeping()
        book.update({"_in_play": self._in_play.copy(), "_left": dict(self._left),
                     "_last_side": self._last_side, "_throw_over": self._throw_over,
                     "_over": self._over, "_void": self._void,
                     "_steps_in_throw": self._steps_in_throw})
        return book
