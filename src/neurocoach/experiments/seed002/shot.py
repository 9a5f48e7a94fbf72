"""``shot`` (ours): a learnt aim and size for the physics oracle's scripted stroke.

Behaviour cloning (``bc``) regresses every action of every step. The oracle's episodes
are one stroke each: go over the balls to 3 mm behind the red ball, strike once, back
off (:func:`~neurocoach.world.precision_ball.oracle.strike_plan`). What changes from one
start to the next is two numbers, the strike's turn off the line to the jack and its
size. :class:`ShotPolicy` learns those two from the start's observation and plays the
same stroke; this is learning the parameters of a motor primitive for a new situation,
as Kober et al. (2012, "Reinforcement learning to adjust parametrized motor primitives
to new situations", Autonomous Robots 33) and da Silva et al. (2012, "Learning
parameterized skills", ICML) do, here from demonstrations instead of rewards.

* Data: the oracle's demonstrations (the same episodes ``bc`` learns from,
  :func:`~neurocoach.experiments.seed002.demos.play_demonstrations`), each seen through
  its first observation and its strike (``shot``); the ones the oracle lost are left
  out. The agent takes no environment step and sees no reward.
* Inputs (:func:`shot_features`), all from the observation: the line from the red ball
  to the jack (length, direction), the red ball's position, and the blue balls'
  offsets along and across that line. The seed's observation shows one blue ball,
  the one closest to the jack; the study makes the agent's env with
  ``observe_opponents=True``, which adds every blue ball, and the features list them
  nearest the line first. In 21 of 400 stage-3 starts the only ball in the way is
  the one the seed's observation leaves out (one-off script).
* Size margin: 0.05 is added to every predicted size. The oracle aims 0.02 m past the
  jack, so a strike a little hard still wins and one a little soft stops short:
  played with their size changed by +0.03 or +0.06, the oracle's won blocked shots
  (68 of 400 starts) all won again; by -0.03 0.85 of them, by -0.06 0.75.
* Targets: the turn (rad) and the size less the textbook size for the start
  (:func:`~neurocoach.world.precision_ball.oracle.textbook_size`), so a start with
  nothing to learn asks for (0, 0).
* Regressor: scikit-learn's ``ExtraTreesRegressor``. On blocked starts the oracle's shot
  jumps from one start to the next (a cut on either side, a carom); a mean-squared fit
  of a smooth function averages such targets, and a tree ensemble with leaves of one
  sample keeps them apart more often. One-off scripts, stage 3, 4500 demonstrations,
  400 test starts (SeedSequence 999-996; oracle 0.9275): 300 extra trees 0.8675
  (clear starts 1.0, blocked 0.45), with leaves of 5 samples 0.86, a random forest
  0.855; 100 extra trees (the study's) 0.865, and this class with them 0.8625; the
  textbook shot 0.8025; ``bc`` from 3000 demonstrations 0.8125 (docs/seed002_study.md).

In the study (stage 3, 3 seeds x 100 final episodes, 4000 demonstrations each):
0.87 test success (0.88, 0.90, 0.83); 0.86 (0.88, 0.89, 0.81) on the seed's
observation without the size margin, ``bc`` 0.84 on the same episodes, the oracle's
anchor 0.92 (its search replayed on the same episodes 0.91, so 0.956 of it). With
``--seed 1`` (other demonstrations and episodes): 0.88 (0.86, 0.93, 0.85), the oracle
0.90 on the same episodes, 0.978 of it.

Written here: no maintained library fits primitive parameters to a Gymnasium env's
demonstrations; the regression is scikit-learn's, the stroke the oracle's.
"""

from __future__ import annotations

import logging
import shutil
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.experiments.seed002.config import env_kwargs, env_options
from neurocoach.experiments.seed002.demos import play_demonstrations
from neurocoach.experiments.seed002.runs import (
    CHECKPOINT_DIR,
    RESULT_FILE,
    STATE_FILE,
    evaluate_success,
    run_seeds,
)
from neurocoach.store.run_dir import code_version, write_json_exclusive
from neurocoach.store.sealed import seal_files
from neurocoach.world.precision_ball.env import OBSERVATION_SLICES, PrecisionBallEnv
from neurocoach.world.precision_ball.oracle import strike_plan, textbook_size
from neurocoach.world.precision_ball.physics import ACTION_PERIOD_S

logger = logging.getLogger(__name__)

__all__ = ["FEATURE_NAMES", "MODEL_FILE", "ShotPolicy", "feature_names",
           "fit_from_demonstrations", "shot_features", "train_shot_run"]

#: The fitted policy's file in a run's checkpoint directory.
MODEL_FILE = "model.joblib"

#: Columns of :func:`shot_features` from the seed's observation (one blue ball seen).
FEATURE_NAMES = ("jack_distance_m", "line_x", "line_y", "red_x_m", "red_y_m",
                 "blue_along_m", "blue_across_m", "blue_along_fraction", "blue_off_line_m",
                 "blue_seen")
_BALL_FEATURES = ("along_m", "across_m", "along_fraction", "off_line_m", "seen")


def feature_names(n_opponents: int | None = None) -> tuple[str, ...]:
    """Column names of :func:`shot_features`: :data:`FEATURE_NAMES` without
    ``opponents``, else five per opponent ball (``opp0_...`` nearest the line)."""
    if n_opponents is None:
        return FEATURE_NAMES
    return FEATURE_NAMES[:5] + tuple(f"opp{i}_{name}" for i in range(int(n_opponents))
                                     for name in _BALL_FEATURES)


def _ball_columns(balls: np.ndarray, red: np.ndarray, u: np.ndarray, dist: np.ndarray
                  ) -> list[np.ndarray]:
    """Along, across, along / length, unsigned across and seen for balls (n, 2); a
    ball at (0, 0) is off the court (all five 0)."""
    seen = np.any(balls != 0.0, axis=1)
    rel = balls - red
    along = np.where(seen, np.sum(rel * u, axis=1), 0.0)
    across = np.where(seen, rel[:, 1] * u[:, 0] - rel[:, 0] * u[:, 1], 0.0)
    return [along, across, along / np.maximum(dist, 1e-9), np.abs(across),
            seen.astype(float)]


def shot_features(observation: np.ndarray, desired_goal: np.ndarray,
                  opponents: np.ndarray | None = None) -> np.ndarray:
    """Inputs of the shot regressor, from observations of stages 2 and 3.

    Parameters
    ----------
    observation : ndarray, shape (n, 39) or (39,)
        The env's ``observation`` (the seed's 13 variables).
    desired_goal : ndarray, shape (n, 3) or (3,)
        The jack's centre (m).
    opponents : ndarray, shape (n, 3 k) or (3 k,), optional
        The env's ``opponents`` (``observe_opponents=True``): every blue ball's x, y,
        z, zeros for one off the court. Without it the observation's one blue ball is
        used.

    Returns
    -------
    ndarray, shape (n, 10) or (n, 5 + 5 k)
        :func:`feature_names`: the line red ball -> jack (length in m, unit
        direction), the red ball's x, y (m), then per blue ball its offset along and
        across the line (m), along as a fraction of the length, across unsigned (m),
        and 1 where it is on the court (else 0 and its offsets 0). With
        ``opponents`` the balls come nearest the segment red ball -> jack first, so
        that the first is the one in the way if any is.
    """
    obs = np.atleast_2d(np.asarray(observation, dtype=float))
    jack = np.atleast_2d(np.asarray(desired_goal, dtype=float))[:, :2]
    red = obs[:, OBSERVATION_SLICES["red_pos"]][:, :2]
    line = jack - red
    dist = np.linalg.norm(line, axis=1)
    u = line / np.maximum(dist, 1e-9)[:, None]
    head = [dist, u[:, 0], u[:, 1], red[:, 0], red[:, 1]]
    if opponents is None:
        blue = obs[:, OBSERVATION_SLICES["blue_pos"]][:, :2]
        return np.column_stack(head + _ball_columns(blue, red, u, dist))
    opp = np.atleast_2d(np.asarray(opponents, dtype=float))
    if opp.ndim != 2 or opp.shape[0] != len(obs) or opp.shape[1] % 3:
        raise InputError(f"opponents must be (n, 3 k) for {len(obs)} observations; got "
                         f"shape {opp.shape}.")
    opp = opp.reshape(len(obs), -1, 3)
    xy = opp[:, :, :2]
    rel = xy - red[:, None]
    t = np.clip(np.sum(rel * u[:, None], axis=2) / np.maximum(dist, 1e-9)[:, None], 0.0, 1.0)
    off_segment = np.linalg.norm(rel - t[:, :, None] * line[:, None], axis=2)
    off_segment[~np.any(xy != 0.0, axis=2)] = np.inf  # balls off the court go last
    order = np.argsort(off_segment, axis=1, kind="stable")
    columns = list(head)
    for k in range(opp.shape[1]):
        ball = xy[np.arange(len(obs)), order[:, k]]
        columns += _ball_columns(ball, red, u, dist)
    return np.column_stack(columns)


class ShotPolicy:
    """Picks the strike's aim and size from the start; the oracle's stroke plays it.

    Parameters
    ----------
    env_kwargs : dict
        The env's keyword arguments (stage 2 or 3): ball radii, friction and rolling
        resistance for the textbook size and the stroke; with ``observe_opponents``
        True the policy reads every blue ball from the observation's ``opponents``.
    n_estimators : int, default 300
        Trees of the ``ExtraTreesRegressor`` (1-10000).
    min_samples_leaf : int, default 1
        Its smallest leaf (>= 1).
    size_margin : float, default 0.0
        Added to every predicted size, 0-0.2. A strike a little too hard still wins
        (the ball is aimed past the touching point) where one a little too soft stops
        short, so a margin moves the regression's errors to the safe side.
    random_state : int, default 0

    Notes
    -----
    :meth:`predict` has Stable-Baselines3's signature; the stroke is a plan that runs
    over the episode, so it is returned as ``state`` and must be passed back, with
    ``episode_start`` True on an episode's first step (as for SB3's recurrent policies).
    """

    def __init__(self, env_kwargs: dict[str, Any], n_estimators: int = 300,
                 min_samples_leaf: int = 1, size_margin: float = 0.0,
                 random_state: int = 0) -> None:
        from sklearn.ensemble import ExtraTreesRegressor

        env = PrecisionBallEnv(**env_kwargs)
        if env.stage == 1:
            raise InputError("the shot agent plays strikes: it needs stage 2 or 3; got "
                             "stage 1.")
        radii = env.sim.radii
        self.env_kwargs = dict(env.init_kwargs)
        self.observe_opponents = bool(env.observe_opponents)
        self.size_margin = check_float("size_margin", size_margin, min_value=0.0,
                                       max_value=0.2)
        self.red_radius_m = float(radii[env._active_red])
        self.jack_radius_m = float(radii[0])
        self.blue_radius_m = float(radii[env.sim.blue[0]]) if len(env.sim.blue) else 0.0
        env.close()
        self.regressor = ExtraTreesRegressor(
            n_estimators=check_int("n_estimators", n_estimators, min_value=1,
                                   max_value=10_000),
            min_samples_leaf=check_int("min_samples_leaf", min_samples_leaf, min_value=1),
            random_state=int(random_state))
        self.n_fitted = 0

    def _textbook(self, observation: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
        red = np.atleast_2d(observation)[:, OBSERVATION_SLICES["red_pos"]]
        jack = np.atleast_2d(desired_goal)
        kw = self.env_kwargs
        return np.array([textbook_size(r, j, self.red_radius_m, self.jack_radius_m,
                                       kw["friction"], kw["rolling_resistance"])
                         for r, j in zip(red, jack)])

    def _features(self, observation: np.ndarray, desired_goal: np.ndarray,
                  opponents: np.ndarray | None) -> np.ndarray:
        if self.observe_opponents and opponents is None:
            raise InputError("this shot policy reads every opponent ball, and the "
                             "observation has no 'opponents' (make the env with "
                             "observe_opponents=True).")
        return shot_features(observation, desired_goal,
                             opponents if self.observe_opponents else None)

    def fit(self, observation: np.ndarray, desired_goal: np.ndarray,
            shots: np.ndarray, opponents: np.ndarray | None = None) -> ShotPolicy:
        """Fit to demonstrated shots.

        Parameters
        ----------
        observation : ndarray, shape (n, 39)
            First observations of the demonstrations.
        desired_goal : ndarray, shape (n, 3)
        shots : ndarray, shape (n, 2)
            Their strikes: turn off the line to the jack (rad) and size.
        opponents : ndarray, shape (n, 3 k), optional
            The first observations' ``opponents``; needed when the env observes them.
        """
        obs = np.asarray(observation, dtype=float)
        shots = np.asarray(shots, dtype=float)
        if obs.ndim != 2 or len(obs) == 0 or shots.shape != (len(obs), 2):
            raise InputError(f"fit needs n >= 1 observations (n, 39) and shots (n, 2); got "
                             f"{obs.shape} and {shots.shape}.")
        targets = np.column_stack([shots[:, 0],
                                   shots[:, 1] - self._textbook(obs, desired_goal)])
        self.regressor.fit(self._features(obs, desired_goal, opponents), targets)
        self.n_fitted = len(obs)
        return self

    def shot(self, observation: np.ndarray, desired_goal: np.ndarray,
             opponents: np.ndarray | None = None) -> np.ndarray:
        """The strikes (n, 2) for starts: turn (rad) and size in [0.02, 1]."""
        if not self.n_fitted:
            raise RuntimeError("ShotPolicy.fit must come before shot or predict.")
        obs = np.atleast_2d(np.asarray(observation, dtype=float))
        turn, extra = self.regressor.predict(self._features(obs, desired_goal, opponents)).T
        size = self._textbook(obs, desired_goal) + extra + self.size_margin
        return np.column_stack([turn, np.clip(size, 0.02, 1.0)])

    def _plan(self, observation: np.ndarray, desired_goal: np.ndarray,
              opponents: np.ndarray | None):
        (turn, size), = self.shot(observation, desired_goal,
                                  None if opponents is None else opponents[None])
        grip = observation[OBSERVATION_SLICES["grip_pos"]]
        red = observation[OBSERVATION_SLICES["red_pos"]]
        blues = [observation[OBSERVATION_SLICES["blue_pos"]]] if opponents is None \
            else list(opponents.reshape(-1, 3))
        blues = [b for b in blues if np.any(b != 0.0)]
        balls = [red, desired_goal, *blues]
        radii = [self.red_radius_m, self.jack_radius_m] + [self.blue_radius_m] * len(blues)
        return strike_plan(grip, red, desired_goal, self.red_radius_m, np.array(balls),
                           np.array(radii), float(turn), float(size))

    def predict(self, observation: dict[str, np.ndarray], state: Any = None,
                episode_start: np.ndarray | None = None, deterministic: bool = True
                ) -> tuple[np.ndarray, Any]:
        """The action(s) for an observation dict, SB3-style; ``state`` carries the plans.

        Parameters
        ----------
        observation : dict
            ``observation`` (39,) or (n, 39) and ``desired_goal`` (3,) or (n, 3);
            ``opponents`` (3 k,) or (n, 3 k) too when the env observes them.
        state : list of plans or None
            What the previous call returned (None on the first step).
        episode_start : array_like of bool, shape (n,), optional
            True where an episode begins (a new plan is made); None means only where
            ``state`` has none.
        deterministic : bool
            Ignored: the policy has no noise.

        Returns
        -------
        actions : ndarray of float32, shape (3,) or (n, 3)
        state : list of plans
        """
        obs = np.asarray(observation["observation"], dtype=float)
        goal = np.asarray(observation["desired_goal"], dtype=float)
        single = obs.ndim == 1
        obs, goal = np.atleast_2d(obs), np.atleast_2d(goal)
        opp = observation.get("opponents") if self.observe_opponents else None
        if opp is not None:
            opp = np.atleast_2d(np.asarray(opp, dtype=float))
        plans = list(state) if state is not None else [None] * len(obs)
        if len(plans) != len(obs):
            raise InputError(f"state holds {len(plans)} plans for {len(obs)} observations; "
                             "pass back what predict returned.")
        starts = np.zeros(len(obs), bool) if episode_start is None else \
            np.broadcast_to(np.asarray(episode_start, bool), (len(obs),))
        actions = np.zeros((len(obs), 3), dtype=np.float32)
        for i in range(len(obs)):
            if plans[i] is None or starts[i]:
                plans[i] = self._plan(obs[i], goal[i], None if opp is None else opp[i])
            velocity = obs[i, OBSERVATION_SLICES["grip_velp"]] / ACTION_PERIOD_S
            actions[i] = plans[i].act(obs[i, OBSERVATION_SLICES["grip_pos"]], velocity)
        return (actions[0] if single else actions), plans

    def save(self, path: str | Path) -> None:
        """Write the fitted policy (joblib: a pickle, safe to load from your own runs
        only; the study seals it, :mod:`neurocoach.store.sealed`)."""
        import joblib

        joblib.dump(self, Path(path))

    @staticmethod
    def load(path: str | Path, env: Any = None, device: str = "cpu") -> ShotPolicy:
        """Read a policy written by :meth:`save` (``env``, ``device``: SB3's signature,
        unused). Unpickles the file: check its seal first
        (:func:`~neurocoach.experiments.seed002.runs.read_checkpoint_state`)."""
        import joblib

        policy = joblib.load(Path(path))
        if not isinstance(policy, ShotPolicy):
            raise InputError(f"{path} holds a {type(policy).__name__}, not a ShotPolicy.")
        return policy


def fit_from_demonstrations(policy: ShotPolicy, episodes: list[dict[str, Any]]
                            ) -> dict[str, Any]:
    """Fit ``policy`` to the oracle's won demonstrations; what it learnt from.

    Parameters
    ----------
    episodes : list of dict
        From :func:`~neurocoach.experiments.seed002.demos.play_demonstrations` (stage 2
        or 3: each has a ``shot``).

    Returns
    -------
    dict
        ``episodes``, ``transitions`` (all the demonstrations' steps), ``success`` (the
        oracle's share of wins) and ``fitted`` (won episodes fitted).
    """
    won = [e for e in episodes if e["success"] and e["shot"] is not None]
    if not won:
        raise InputError(f"none of the {len(episodes)} demonstrations was won; the shot "
                         "agent needs won ones (more demo_episodes).")
    opponents = None
    if policy.observe_opponents:
        if any("opponents" not in e["obs"] for e in won):
            raise InputError("the demonstrations carry no 'opponents'; play them with "
                             "env_options={'observe_opponents': True}.")
        opponents = np.stack([e["obs"]["opponents"][0] for e in won])
    policy.fit(np.stack([e["obs"]["observation"][0] for e in won]),
               np.stack([e["obs"]["desired_goal"][0] for e in won]),
               np.array([e["shot"] for e in won]), opponents)
    out = {"episodes": len(episodes),
           "transitions": int(sum(len(e["actions"]) for e in episodes)),
           "success": float(np.mean([e["success"] for e in episodes])), "fitted": len(won)}
    logger.info("shot policy fitted: %s", out)
    return out


def train_shot_run(spec, run_dir: Path, settings: dict[str, Any], rng_seed: int,
                   n_eval_episodes: int, n_final_episodes: int, n_workers: int = 1
                   ) -> dict[str, Any]:
    """One ``shot`` run of the study: plan, fit, evaluate; the ``result.json`` of
    :func:`~neurocoach.experiments.seed002.train.train_run`'s shape.

    The demonstrations and the evaluation episodes are drawn from the same streams as
    every agent's (``demo|``, ``eval|``, ``final|``); no environment step is taken, so
    ``timesteps`` is 0 and the curve has one evaluation. A run stopped before its end
    starts again (nothing is checkpointed before the fitted policy).
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    kwargs = env_kwargs(spec.stage, spec.condition, settings)
    streams = run_seeds(rng_seed, spec)
    model_seed, demo_seed = streams["model"], streams["demo"]
    eval_base, final_base = streams["eval_base"], streams["final_base"]
    policy = ShotPolicy(kwargs, n_estimators=int(settings["n_estimators"]),
                        min_samples_leaf=int(settings["min_samples_leaf"]),
                        size_margin=float(settings.get("size_margin", 0.0)),
                        random_state=model_seed)
    episodes = play_demonstrations(spec.stage, spec.condition,
                                   int(settings["demo_episodes"]), demo_seed, n_workers,
                                   env_options=env_options(settings))
    t = time.perf_counter()
    demos = fit_from_demonstrations(policy, episodes)
    fit = {"wall_s": time.perf_counter() - t}
    del episodes
    ckpt, tmp = run_dir / CHECKPOINT_DIR, run_dir / (CHECKPOINT_DIR + ".tmp")
    if tmp.exists():  # left by a run stopped while it wrote its checkpoint
        shutil.rmtree(tmp)
    tmp.mkdir()
    policy.save(tmp / MODEL_FILE)
    write_json_exclusive(tmp / STATE_FILE, {
        "timesteps": 0, "demonstrations": demos,
        "sealed": seal_files(tmp, spec.run_id, exclude=(STATE_FILE,))})
    if ckpt.exists():
        shutil.rmtree(ckpt)
    tmp.rename(ckpt)
    env = PrecisionBallEnv(**kwargs)
    succ, rets = evaluate_success(policy, None, env, range(eval_base,
                                                           eval_base + int(n_eval_episodes)))
    evals = [{"timesteps": 0, "episodes": 0, "test_success": float(np.mean(succ)),
              "test_return": float(np.mean(rets)), "train_success": None,
              "train_return": None}]
    seeds = range(final_base, final_base + int(n_final_episodes))
    succ, rets = evaluate_success(policy, None, env, seeds)
    env.close()
    result = {
        "spec": asdict(spec), "run_id": spec.run_id, "timesteps": 0, "evals": evals,
        "train_episodes": [], "final_test_success": float(np.mean(succ)),
        "final_test_successes": succ, "final_test_return": float(np.mean(rets)),
        "n_final_episodes": int(n_final_episodes), "wall_s": time.perf_counter() - start,
        "resumed_from": None, "demonstrations": demos, "pretrain": fit,
        "seeds": {"model": model_seed, "demo": demo_seed, "eval_base": eval_base,
                  "final_base": final_base},
        "code": [code_version()],  # as train_run: one entry per start
    }
    write_json_exclusive(run_dir / RESULT_FILE, result)
    logger.info("%s: final test success %.2f", spec.run_id, result["final_test_success"])
    return result
