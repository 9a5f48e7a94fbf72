"""Which learner needs the fewest trials at a given decoder quality (seed 000's Fig. 6, ours).

The experiment, as a function of a config that returns ``compare.json``:

1. **The throws.** The throw grid (:class:`~neurocoach.learn.throw_actions.ThrowGrid`,
   210 actions per state) is commanded on the robot's arm for each of the 36 states, and
   every (state, action) is measured by physics twice, on independent streams: a
   *teaching* table (``n_pool_throws`` throws with the performer's noise: what the
   learners' trials draw from) and an *evaluation* table (``n_eval_throws`` fresh throws
   with the robot's noise: how a planned throw is scored).
2. **The oracle** (:func:`~neurocoach.learn.oracle.physics_oracle`), from the best grid
   action of each state, and measured on its own fresh throws.
3. **The learners** (:func:`learner_specs`), each run ``n_runs`` times at every decoder
   balanced accuracy and scored after each budget (trials per state), all through
   :func:`~neurocoach.learn.compare.run_learners` with common random numbers keyed by
   (run, state, action, t). Seed 000's rules run on the grid and, with the factored
   automata, on seed 000's own 2**18 junction cells
   (:class:`~neurocoach.learn.throw_actions.JunctionCells`, thrown through physics
   one throw at a time, so on fewer runs in the small size).
4. **The rows**: per learner, accuracy and budget, the planned throw's success over the
   oracle's (mean over runs, 95 % percentile-bootstrap interval), and the Fig. 6
   curves: the share of (run, state) pairs whose trial-``t`` action is a winning
   action (within :data:`WINNING_MARGIN` of the best grid action's evaluated success).

Seed 000's rules on its own action space: the 2**18 junction cells are enacted as their
centres (see :mod:`neurocoach.learn.throw_actions`); on the grid they act over the same
210 throws as every other learner, with the seed's constants (alpha 0.05, r = +-0.01)
and planning (highest probability, ties to the lowest index).

Deep baselines (``family="deep"``, :mod:`neurocoach.learn.deep_sb3`): Stable-Baselines3 /
sb3-contrib agents (PPO, A2C with one head per grid dimension; SAC, TD3 on the
continuous grid box snapped to the grid; DQN, QR-DQN on the flat 210 grid throws) on the
same grid trials -- the same tapes keyed by (run, state, action, t), the same channel,
the same budgets and the same scoring. They are slow, so they get their own number of
runs (``deep_runs``, the rows' ``runs``) at their own decoder accuracies
(``deep_accuracies``, binary channel only: SB3 keeps every transition, so a channel that
leaves trials unused is refused for them). Read SAC's and TD3's rows against
``reference.box_centre_actions``: an untrained actor outputs nearly the centre of the
box, which snaps to no aim offset and an elevation of 40 or 50 deg, and those throws are
already close to the oracle's (40 deg: 0.991 of it at seed 0, small size), so their
plans start there. Rainbow has no row: no Rainbow implementation is installed (see the README).

Decoder channels (``channels``): ``"binary"`` -- the symmetric binary channel at each of
``accuracies`` -- and ``"eeg"`` -- the closed loop's simulated EEG and detectors
(:mod:`neurocoach.bci.eeg_channel`), for the grid's table learners; its rows'
``decoder_accuracy`` is its measured balanced accuracy and their ``channel`` is
``"eeg"``; its measured confusion is under ``channels.eeg`` in ``compare.json``.

Who throws during teaching (``performer``): ``"robot"`` (default; the robot throws what
the learner chooses while the person watches, and the watcher's ErrP judges it, as
observed-error ErrPs do) or ``"expert"`` (a median expert enacts the choice with human
motor noise, as seed 000's experts threw; the plan is still scored on the robot).

Streams (children of ``SeedSequence(rng_seed)``): teaching table ``(1, s, a)``, evaluation
table ``(2, s, a)``, oracle ``(3, ...)``, grid trials ``(4, run, s, a)``, learners
``(5, crc32(name), channel index, batch of runs)`` (the channel index is the accuracy's
index in ``accuracies``, or in ``deep_accuracies`` for deep learners, and 1000 for the
EEG channel), calibration panel ``(6, ...)``, junction trials ``(7, run, s, a, t)``,
junction evaluation ``(8, s, a)``, EEG channel ``(9, ...)``.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.util
import logging
import time
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach._validate import InputError, check_int, check_option
from neurocoach.bci.eeg_channel import EEGChannel, EEGChannelConfig, build_eeg_channel
from neurocoach.engine import Engine, LocalEngine
from neurocoach.learn.bandits import UCB1, ThompsonSampling
from neurocoach.learn.compare import (
    LearnerSpec,
    TableEvaluator,
    TableWorld,
    mean_and_ci95,
    oracle_ratio,
    run_learners,
    runs_from_arrays,
    runs_to_arrays,
)
from neurocoach.learn.deep_bandit import action_index
from neurocoach.learn.deep_sb3 import ALGORITHMS as DEEP_ALGORITHMS
from neurocoach.learn.deep_sb3 import SB3BanditLearner
from neurocoach.learn.factored import FactoredAutomaton
from neurocoach.learn.linear_automata import LinearAutomaton
from neurocoach.learn.oracle import OracleResult, physics_oracle
from neurocoach.learn.pursuit import PursuitAutomaton
from neurocoach.learn.seed_rules import DenseSeedAutomaton, SeedAutomatonLearner
from neurocoach.learn.tabular import DoubleQLearning, MaxminQLearning, QLearning
from neurocoach.learn.throw_actions import (
    EXPERT_NOISE,
    ROBOT_NOISE,
    JunctionCells,
    JunctionEvaluator,
    JunctionTrialWorld,
    ThrowGrid,
    calibration_quantiser,
    command_throws,
    state_distance_m,
    success_rates,
)
from neurocoach.report.learn_figures import save_fig6, save_oracle_ratio
from neurocoach.store import run_dir as rd
from neurocoach.store import run_store
from neurocoach.world.ring_throw import N_STATES

logger = logging.getLogger(__name__)

SIZES = ("small", "paper")
PERFORMERS = ("robot", "expert")
KIND = "learn-compare"
RESULTS_FILENAME = "compare.json"
FIGURE_FILENAME = "fig6_winning_action.png"
RATIO_FIGURE_FILENAME = "oracle_ratio.png"
#: An action is "winning" when its evaluated success is within this of the best grid action's.
WINNING_MARGIN = 0.02

(_POOL, _EVAL, _ORACLE, _ENV, _LEARNER, _CALIBRATION, _ENV_JUNCTION, _EVAL_JUNCTION,
 _EEG_CHANNEL) = range(1, 10)
CHANNELS = ("binary", "eeg")
#: Why the comparison has no Rainbow row.
RAINBOW_MISSING = (
    "no row: neither Stable-Baselines3 nor sb3-contrib has Rainbow; the maintained "
    "implementation that would install here (tianshou 2.0.1, "
    "tianshou.algorithm.modelfree.rainbow) is not a project dependency")
_EEG_INDEX = 1000
#: Deep learners of the default learner list: the cheap ones (PPO, A2C, DQN take seconds
#: a run; SAC, TD3 and QR-DQN tens of seconds to minutes, so they are asked for by name).
DEFAULT_DEEP = ("ppo", "a2c", "dqn")

#: Seed 000's own statements that the rows can be read against (never mixed into ours).
SEED_REPORTED: dict[str, Any] = {
    "fig6": ("the proposed probabilistic RL (PRL) converges faster than DQL1 [40], DQL2 [41], "
             "Rainbow [42] and DRL [43] (probability of the winning action against "
             "iteration); the figure prints no numbers"),
    "trials_per_state": {"per_expert_session": 50, "experts": 10, "total": 500},
    "errp_detector": {"sensitivity": 0.89, "specificity": 0.97, "balanced_accuracy": 0.93},
    "robot_success_rate": 0.78,
    "action_space": "2**18 junction cells per state (section I)",
}


@dataclass(frozen=True)
class CompareConfig:
    """Every parameter of a comparison.

    Parameters
    ----------
    size : {"small", "paper"}
    n_runs : int
        Runs of every grid learner at every accuracy (the rows' ``runs``).
    budgets : tuple of int
        Trials per state after which plans are scored.
    accuracies : tuple of float
        Decoder balanced accuracies (symmetric channel).
    n_pool_throws : int
        Throws per (state, action) of the teaching table.
    n_eval_throws : int
        Fresh robot throws per (state, action) of the evaluation table.
    oracle_search_throws, oracle_measure_throws : int
        Throws per candidate in the oracle's search, and fresh throws of its result.
    performer : {"robot", "expert"}
        Who throws during teaching.
    grid_elevation_deg, grid_along_m, grid_left_m : tuple of float
        The throw grid (:class:`~neurocoach.learn.throw_actions.ThrowGrid`).
    learners : tuple of str
        Names from :func:`learner_specs` (grid and junction).
    junction_runs : int
        Runs of the junction-cell learners (thrown one by one through physics).
    junction_budgets : tuple of int
    junction_eval_throws : int
        Fresh robot throws per planned junction cell.
    calibration_experts, calibration_throws_per_expert : int
        The panel whose throws fix the junction quantiser's ranges.
    runs_per_batch : int
        Grid runs one learner object holds at once (its stream is keyed per batch).
    junction_runs_per_batch : int
        The same for the junction-cell learners.
    n_jobs : int
        Worker processes for the tables, the oracle and the batches (1: this process).
    deep_runs : int
        Runs of every deep learner (the rows' ``runs``).
    deep_accuracies : tuple of float
        Binary-channel accuracies at which the deep learners run.
    deep_runs_per_batch : int
        Deep runs per batch (each run trains its own agent).
    channels : tuple of str
        ``"binary"`` and/or ``"eeg"`` (:data:`CHANNELS`); the command's default adds
        ``"eeg"``.
    eeg_detectors : {"ours", "paper"}
    eeg_calibration_trials, eeg_pool_trials : int
        The EEG channel's calibration trials and decoded trials per true class
        (:class:`~neurocoach.bci.eeg_channel.EEGChannelConfig`).
    """

    size: str = "small"
    n_runs: int = 100
    budgets: tuple[int, ...] = (10, 20, 50, 100)
    accuracies: tuple[float, ...] = (0.6, 0.7, 0.8, 0.9, 1.0)
    n_pool_throws: int = 100
    n_eval_throws: int = 200
    oracle_search_throws: int = 200
    oracle_measure_throws: int = 2000
    performer: str = "robot"
    grid_elevation_deg: tuple[float, ...] = ThrowGrid.elevation_deg
    grid_along_m: tuple[float, ...] = ThrowGrid.along_m
    grid_left_m: tuple[float, ...] = ThrowGrid.left_m
    learners: tuple[str, ...] = ()
    junction_runs: int = 4
    junction_budgets: tuple[int, ...] = (10, 20, 50)
    junction_eval_throws: int = 50
    calibration_experts: int = 10
    calibration_throws_per_expert: int = 100
    runs_per_batch: int = 25
    junction_runs_per_batch: int = 2
    n_jobs: int = 2
    deep_runs: int = 10
    deep_accuracies: tuple[float, ...] = (0.9,)
    deep_runs_per_batch: int = 1
    channels: tuple[str, ...] = ("binary",)
    eeg_detectors: str = "ours"
    eeg_calibration_trials: int = 400
    eeg_pool_trials: int = 1000

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):  # a stored config's lists are tuples again
            if isinstance(getattr(self, field.name), list):
                object.__setattr__(self, field.name, tuple(getattr(self, field.name)))
        check_option("size", self.size, SIZES)
        check_int("n_runs", self.n_runs, min_value=1)
        check_int("junction_runs", self.junction_runs, min_value=0)
        for name in ("budgets", "junction_budgets"):
            values = getattr(self, name)
            if not values and name == "budgets":
                raise InputError("budgets must name at least one budget; got ().")
            for b in values:
                check_int(f"{name}[i]", b, min_value=1, max_value=10_000)
        for name in ("accuracies", "deep_accuracies"):
            for acc in getattr(self, name):
                if not 0.5 < float(acc) <= 1.0:
                    raise InputError(f"{name} must lie in (0.5, 1]; got {acc!r}.")
        check_int("deep_runs", self.deep_runs, min_value=0)
        check_int("deep_runs_per_batch", self.deep_runs_per_batch, min_value=1, max_value=1000)
        if not self.channels:
            raise InputError("channels must name at least one channel; got ().")
        for name in self.channels:
            check_option("channels[i]", name, CHANNELS)
        if "binary" not in self.channels and not self.accuracies:
            raise InputError("the binary channel needs accuracies; got ().")
        self.eeg_config  # checks the EEG channel's parameters
        for name in ("n_pool_throws", "n_eval_throws", "oracle_search_throws",
                     "oracle_measure_throws", "junction_eval_throws", "calibration_experts",
                     "calibration_throws_per_expert"):
            check_int(name, getattr(self, name), min_value=1)
        check_option("performer", self.performer, PERFORMERS)
        check_int("n_jobs", self.n_jobs, min_value=1, max_value=64)
        check_int("runs_per_batch", self.runs_per_batch, min_value=1, max_value=1000)
        check_int("junction_runs_per_batch", self.junction_runs_per_batch, min_value=1,
                  max_value=1000)
        known = learner_specs(self.grid.dims, (2,) * 18)
        for name in self.learners:
            check_option("learners[i]", name, sorted(known))
        deep = [n for n in self.learners if known[n].family == "deep"]
        if deep and "binary" not in self.channels:
            raise InputError(f"deep learners {deep} run on the binary channel only (SB3 keeps "
                             f"every trial, the EEG channel leaves some unused); got channels "
                             f"{self.channels}.")

    @classmethod
    def preset(cls, size: str, **overrides: Any) -> CompareConfig:
        """The ``small`` or ``paper`` preset with ``overrides`` applied."""
        check_option("size", size, SIZES)
        return cls(**{**PRESETS[size], "size": size, **overrides})

    @property
    def eeg_config(self) -> EEGChannelConfig:
        """The EEG channel's parameters."""
        return EEGChannelConfig(detectors=self.eeg_detectors,
                                n_calibration_trials=self.eeg_calibration_trials,
                                n_pool_trials=self.eeg_pool_trials)

    @property
    def grid(self) -> ThrowGrid:
        """The throw grid the grid learners act over."""
        return ThrowGrid(tuple(self.grid_elevation_deg), tuple(self.grid_along_m),
                         tuple(self.grid_left_m))

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def default_learners() -> tuple[str, ...]:
    """Every table learner of :func:`learner_specs`, in its order, and :data:`DEFAULT_DEEP`.

    The deep learners are left out (with a warning) when Stable-Baselines3 (the ``rl``
    extra) is not installed.
    """
    specs = learner_specs(ThrowGrid().dims, (2,) * 18)
    table = tuple(n for n, s in specs.items() if s.family == "table")
    if importlib.util.find_spec("stable_baselines3") is None:
        logger.warning("stable-baselines3 is not installed (the rl extra): no deep learners.")
        return table
    return table + DEFAULT_DEEP


def learner_groups() -> dict[str, tuple[str, ...]]:
    """Named lists of learners: ``default``, ``table``, ``deep``, ``all``."""
    specs = learner_specs(ThrowGrid().dims, (2,) * 18)
    table = tuple(n for n, s in specs.items() if s.family == "table")
    deep = tuple(n for n, s in specs.items() if s.family == "deep")
    return {"default": default_learners(), "table": table, "deep": deep, "all": table + deep}


PRESETS: dict[str, dict[str, Any]] = {
    # minutes on 2 cores
    "small": dict(n_runs=100, budgets=(10, 20, 50, 100), n_pool_throws=100, n_eval_throws=200,
                  oracle_search_throws=200, oracle_measure_throws=2000, junction_runs=4,
                  junction_budgets=(10, 20, 50), junction_eval_throws=50,
                  calibration_throws_per_expert=100, runs_per_batch=25, deep_runs=10,
                  deep_accuracies=(0.9,), eeg_calibration_trials=400, eeg_pool_trials=1000),
    # the issue's full table: >= 100 runs, budgets up to 500 (seed 000's trials per state)
    "paper": dict(n_runs=100, budgets=(10, 20, 50, 100, 500), n_pool_throws=1000,
                  n_eval_throws=2000, oracle_search_throws=1000, oracle_measure_throws=8000,
                  junction_runs=100, junction_budgets=(10, 20, 50, 100, 500),
                  junction_eval_throws=200, calibration_throws_per_expert=1800,
                  runs_per_batch=5, deep_runs=20, deep_accuracies=(0.6, 0.7, 0.8, 0.9, 1.0),
                  eeg_calibration_trials=2000, eeg_pool_trials=4000),
}


# ---------------------------------------------------------------------- learners
def learner_specs(grid_dims: tuple[int, ...], junction_dims: tuple[int, ...]
                  ) -> dict[str, LearnerSpec]:
    """Every learner of the comparison, by name.

    Grid learners act over the ``prod(grid_dims)`` grid actions; names ending in
    ``@junction`` over seed 000's ``prod(junction_dims)`` cells. ``+surrogate`` and
    ``+posterior`` name the reward model (:mod:`neurocoach.learn.noisy_rewards`); no
    suffix is the decoded bit. Constants are textbook defaults chosen before any run,
    not tuned: automaton steps 0.1 (L_R-P penalty 0.01), Q-learning alpha 0.1 and
    epsilon 0.1, UCB1's c = 1; seed 000's rules keep its alpha = 0.05, r = +-0.01. The
    deep learners (``family="deep"``: ``ppo``, ``a2c``, ``sac``, ``td3``, ``dqn``,
    ``qrdqn``, each also ``+surrogate``) use the libraries' defaults as
    :mod:`neurocoach.learn.deep_sb3` lists them, and observe the state's (distance, tilt,
    pan) features; ``ppo-onehot`` and ``sac-onehot`` observe the state one-hot (the
    control: no similarity between boxes is given, though the network's biases and
    output layer are still shared by all states).
    """
    n_grid = int(np.prod(grid_dims))
    n_junction = int(np.prod(junction_dims))
    specs: list[LearnerSpec] = []

    def add(name, make, reward="raw", space="grid"):
        specs.append(LearnerSpec(name, make, reward, space))

    for rule in ("paper", "paper-mended", "normalised"):
        add(f"seed-{rule}", functools.partial(_seed_rule, n_grid, rule))
    for reward in ("raw", "surrogate", "posterior"):
        suffix = "" if reward == "raw" else f"+{reward}"
        add(f"lri{suffix}", functools.partial(_linear, n_grid, "lri"), reward)
        if reward != "posterior":
            add(f"lrp{suffix}", functools.partial(_linear, n_grid, "lrp"), reward)
        add(f"pursuit{suffix}", functools.partial(_pursuit, n_grid), reward)
        if reward != "posterior":
            add(f"factored-lri{suffix}", functools.partial(_factored, grid_dims, "lri"), reward)
        add(f"factored-pursuit{suffix}", functools.partial(_factored, grid_dims, "pursuit"),
            reward)
        if reward != "posterior":
            add(f"q-learning{suffix}", functools.partial(_tabular, QLearning, n_grid), reward)
        add(f"ucb1{suffix}", functools.partial(_ucb, n_grid), reward)
        add(f"thompson{suffix}", functools.partial(_thompson, n_grid), reward)
    add("double-q", functools.partial(_tabular, DoubleQLearning, n_grid))
    add("maxmin-q", functools.partial(_tabular, MaxminQLearning, n_grid))
    add("seed-normalised@junction", functools.partial(_seed_rule, n_junction, "normalised"),
        space="junction")
    add("factored-lri@junction", functools.partial(_factored, junction_dims, "lri"),
        space="junction")
    add("factored-pursuit+posterior@junction",
        functools.partial(_factored, junction_dims, "pursuit"), "posterior", "junction")
    for algorithm in DEEP_ALGORITHMS:
        for reward in ("raw", "surrogate"):
            suffix = "" if reward == "raw" else f"+{reward}"
            specs.append(LearnerSpec(f"{algorithm}{suffix}",
                                     functools.partial(_deep, algorithm, tuple(grid_dims)),
                                     reward, "grid", "deep"))
    # the control of what the state features give: one-hot states (no similarity given)
    for algorithm in ("ppo", "sac"):
        specs.append(LearnerSpec(f"{algorithm}-onehot",
                                 functools.partial(_deep, algorithm, tuple(grid_dims),
                                                   observation="onehot"), "raw", "grid", "deep"))
    return {s.name: s for s in specs}


def _deep(algorithm, dims, n_rows, reward, observation="features"):
    return SB3BanditLearner(n_rows, algorithm, dims, reward, observation=observation)


def _seed_rule(n_actions, rule, n_rows, reward):
    if n_actions <= 4096:  # the throw grid: the dense transcription, all rows at once
        return DenseSeedAutomaton(n_rows, n_actions, rule=rule)
    return SeedAutomatonLearner(n_rows, n_actions, rule=rule)


def _linear(n_actions, scheme, n_rows, reward):
    return LinearAutomaton(n_rows, n_actions, scheme=scheme, a=0.1, b=0.01, reward=reward)


def _pursuit(n_actions, n_rows, reward):
    return PursuitAutomaton(n_rows, n_actions, rate=0.1, reward=reward)


def _factored(dims, scheme, n_rows, reward):
    return FactoredAutomaton(n_rows, dims, scheme=scheme, rate=0.1, reward=reward)


def _tabular(cls, n_actions, n_rows, reward):
    return cls(n_rows, n_actions, learning_rate=0.1, epsilon=0.1, reward=reward)


def _ucb(n_actions, n_rows, reward):
    return UCB1(n_rows, n_actions, reward=reward)


def _thompson(n_actions, n_rows, reward):
    return ThompsonSampling(n_rows, n_actions, reward=reward)


# ------------------------------------------------------------------------ worlds
@dataclass
class GridTables:
    """Measured success of every grid action: teaching (performer) and evaluation (robot)."""

    teach: np.ndarray
    evaluate: np.ndarray


def _workers(engine: Engine | None, config: CompareConfig) -> int:
    """Parts to split the states into: one per worker, no part empty."""
    return min(N_STATES, config.n_jobs if engine is None else engine.workers)


def _parallel(engine: Engine | None, function, jobs: list[tuple]) -> list:
    if engine is None:
        return [function(*job) for job in jobs]
    with closing(engine.imap(function, jobs)) as results:
        return list(results)


def _table_part(states, actions, grid, n_throws, noise, rng_seed, kind):
    params = grid.parameters(actions)
    q, qdot = command_throws(state_distance_m(states), params[:, 0], params[:, 1], params[:, 2])
    return success_rates(q, qdot, states, actions, n_throws, noise, rng_seed, kind)


def grid_tables(grid: ThrowGrid, config: CompareConfig, rng_seed: int,
                engine: Engine | None = None) -> GridTables:
    """Measure every (state, grid action) by physics, on two independent streams.

    Each (state, action) has its own stream, so splitting the work over processes does
    not change a number.
    """
    states = np.repeat(np.arange(N_STATES), grid.n_actions)
    actions = np.tile(np.arange(grid.n_actions), N_STATES)
    # parts of the work (each (state, action) has its own stream: any split gives alike)
    parts = np.array_split(np.arange(len(states)), 4 * _workers(engine, config))
    performer = ROBOT_NOISE if config.performer == "robot" else EXPERT_NOISE
    out = []
    for n_throws, noise, kind in ((config.n_pool_throws, performer, _POOL),
                                  (config.n_eval_throws, ROBOT_NOISE, _EVAL)):
        jobs = [(states[i], actions[i], grid, n_throws, noise, rng_seed, kind) for i in parts]
        out.append(np.concatenate(_parallel(engine, _table_part, jobs)).reshape(
            N_STATES, grid.n_actions))
    return GridTables(*out)


def _oracle_part(states, start, rng_seed, n_search, n_measure):
    return physics_oracle(rng_seed, _ORACLE, states=states, start=start, n_search=n_search,
                          n_measure=n_measure)


def oracle(grid: ThrowGrid, tables: GridTables, config: CompareConfig, rng_seed: int,
           engine: Engine | None = None) -> OracleResult:
    """The physics oracle of every state, started from the best grid action."""
    start = grid.parameters(np.argmax(tables.evaluate, axis=1))
    parts = np.array_split(np.arange(N_STATES), _workers(engine, config))
    results = _parallel(engine, _oracle_part, [
        (p, start[p], rng_seed, config.oracle_search_throws, config.oracle_measure_throws)
        for p in parts])
    return OracleResult(np.concatenate([r.parameters for r in results]),
                        np.concatenate([r.success for r in results]),
                        np.concatenate([r.search_success for r in results]),
                        config.oracle_measure_throws)


@dataclass
class _Context:
    """What a worker needs to run every learner of one batch of runs."""

    config: CompareConfig
    rng_seed: int
    tables: GridTables
    winning: np.ndarray
    quantiser: Any
    eeg: EEGChannel | None = None


def _group(spec: LearnerSpec) -> str:
    """Which runs a learner belongs to: ``"grid"``, ``"junction"`` or ``"deep"``."""
    return "deep" if spec.family == "deep" else spec.action_space


def _entries(context: _Context, group: str) -> list[tuple]:
    """(spec, channel, channel index) of every learner of a group."""
    config = context.config
    specs = learner_specs(config.grid.dims, (2,) * 18)
    names = [n for n in config.learners if _group(specs[n]) == group]
    binary = "binary" in config.channels
    accuracies = config.deep_accuracies if group == "deep" else config.accuracies
    entries = [(specs[n], acc, i) for n in names for i, acc in enumerate(accuracies)
               if binary]
    if group == "grid" and context.eeg is not None:
        entries += [(specs[n], context.eeg, _EEG_INDEX) for n in names]
    return entries


def _run_batch(context: _Context, batch: int, runs: tuple[int, ...], space: str
               ) -> list:
    config = context.config
    entries = _entries(context, space)
    if not entries:
        return []
    if space in ("grid", "deep"):
        world = TableWorld(context.tables.teach, context.rng_seed, _ENV, max(config.budgets),
                           runs)
        evaluator = TableEvaluator(context.tables.evaluate)
        budgets, winning = config.budgets, context.winning
    else:
        cells = JunctionCells(context.quantiser)
        noise = ROBOT_NOISE if config.performer == "robot" else EXPERT_NOISE
        world = JunctionTrialWorld(cells, noise, context.rng_seed, _ENV_JUNCTION, runs)
        evaluator = JunctionEvaluator(cells, config.junction_eval_throws, context.rng_seed,
                                      _EVAL_JUNCTION)
        budgets, winning = config.junction_budgets, None
    return run_learners(entries, world, evaluator, batch=batch, budgets=budgets,
                        rng_seed=context.rng_seed, learner_kind=_LEARNER, winning=winning)


@dataclass
class _Checkpoints:
    """A run's finished work in its store: what a resumed run reads instead of redoing."""

    store: run_store.RunStore
    run_id: int

    def load(self, name: str) -> dict[str, np.ndarray] | None:
        saved = self.store.load_checkpoint(self.run_id, name)
        return None if saved is None else saved[1]

    def save(self, name: str, n_runs: int, arrays: dict[str, np.ndarray]) -> None:
        self.store.save_checkpoint(self.run_id, name, n_runs, arrays)


def _run_all(context: _Context, space: str, n_runs: int, runs_per_batch: int, engine: Engine,
             advance: Callable[[int], None], checkpoints: _Checkpoints) -> list[list]:
    """Every batch of a group, each committed to the store as it ends (``"{space}-{b}"``);
    batches already there (a resumed run) are read back, not run again."""
    if not _entries(context, space):
        return []
    batches = [tuple(range(lo, min(lo + runs_per_batch, n_runs)))
               for lo in range(0, n_runs, runs_per_batch)]
    specs = learner_specs(context.config.grid.dims, (2,) * 18)
    results: list[list] = [[] for _ in batches]
    jobs = []
    for b, runs in enumerate(batches):
        saved = checkpoints.load(f"{space}-{b}")
        if saved is None:
            jobs.append((context, b, runs, space))
        else:
            try:
                results[b] = runs_from_arrays(saved, specs)
            except (KeyError, ValueError, TypeError) as err:
                raise InputError(f"--resume: the stored batch {space}-{b} cannot be read "
                                 f"({type(err).__name__}: {err}); the run store is damaged "
                                 "or from another version: start a new run.") from None
            advance(len(runs))
    if jobs:
        with closing(engine.imap(_run_batch, jobs)) as done:  # a failure cancels the rest
            for (_, b, runs, _), result in zip(jobs, done):
                checkpoints.save(f"{space}-{b}", len(runs), runs_to_arrays(result))
                results[b] = result
                advance(len(runs))
    return results


# ----------------------------------------------------------------------- results
def _collect(batches: list[list]) -> dict[tuple[str, float], dict]:
    """Join the batches: per (learner, accuracy), planned success (n_runs, n_states) per budget."""
    out: dict[tuple[str, str, float], dict] = {}
    for batch in batches:
        for record in batch:
            entry = out.setdefault((record.spec.name, record.channel, record.accuracy),
                                   {"spec": record.spec, "planned": {}, "share": [],
                                    "used": []})
            entry["used"].append(record.used_share)
            for b, planned in record.planned_success.items():
                entry["planned"].setdefault(b, []).append(planned)
            if record.winning_share is not None:
                entry["share"].append(record.winning_share)
    for entry in out.values():
        entry["planned"] = {b: np.concatenate(v) for b, v in entry["planned"].items()}
    return out


def _rows(collected: dict, oracle_success: np.ndarray) -> list[dict]:
    rows = []
    for (name, channel, acc), entry in collected.items():
        for b, planned in sorted(entry["planned"].items()):
            ratios = oracle_ratio(planned, oracle_success)
            mean, ci = mean_and_ci95(ratios)
            row = {
                "learner": name,
                "decoder_accuracy": float(acc),
                "budget": int(b),
                "oracle_ratio": mean,
                "ci95": [ci[0], ci[1]],
                "runs": int(len(planned)),
                "success": float(planned.mean()),
                "reward": entry["spec"].reward,
                "action_space": entry["spec"].action_space,
                "family": entry["spec"].family,
                "channel": channel,
            }
            if channel != "binary":
                row["used_share"] = float(np.mean(entry["used"]))
            rows.append(row)
    return rows


def _fig6(collected: dict) -> dict:
    """Fig. 6's curves: per learner and channel, the share of winning actions at each trial.

    ``curves`` are the means over runs (each run's share over its states), ``se`` their
    standard errors over runs (ddof 1; the run is the unit of replication: a deep
    learner's states share one agent), ``runs`` the number of runs.
    """
    out: dict[str, dict] = {"curves": {}, "se": {}, "runs": {}}
    for (name, channel, acc), entry in collected.items():
        if entry["share"]:
            per_run = np.concatenate(entry["share"])  # (n_runs, max_budget)
            key = str(acc) if channel == "binary" else channel
            se = (per_run.std(axis=0, ddof=1) / np.sqrt(len(per_run)) if len(per_run) > 1
                  else np.full(per_run.shape[1], np.nan))
            out["curves"].setdefault(name, {})[key] = per_run.mean(axis=0).tolist()
            out["se"].setdefault(name, {})[key] = se.tolist()
            out["runs"].setdefault(name, {})[key] = int(len(per_run))
    return out


def goal_check(rows: list[dict], accuracy: float = 0.9, budget: int = 50,
               min_runs: int = 100) -> dict:
    """The issue's goal at ``accuracy`` and ``budget`` (binary channel), over >= ``min_runs`` runs.

    ``best_learner`` is the best row with at least ``min_runs`` runs (the issue's
    criterion; the best of all rows when none has that many), and ``met`` says whether
    it reaches 0.9 of the oracle. ``best_any_runs`` is the best row whatever its runs
    (a deep learner, run fewer times), so a short row is reported but cannot meet the
    goal or hide the row that does.
    """
    cell = [r for r in rows if r["decoder_accuracy"] == accuracy and r["budget"] == budget
            and r.get("channel", "binary") == "binary"]
    if not cell:
        return {"decoder_accuracy": accuracy, "budget": budget, "measured": False}
    enough = [r for r in cell if r["runs"] >= min_runs]
    best = max(enough or cell, key=lambda r: r["oracle_ratio"])
    best_any = max(cell, key=lambda r: r["oracle_ratio"])
    seed = {r["learner"]: r["oracle_ratio"] for r in cell if r["learner"].startswith("seed-")}
    deep = {r["learner"]: {"oracle_ratio": r["oracle_ratio"], "ci95": r["ci95"], "runs": r["runs"]}
            for r in cell if r.get("family") == "deep"}
    return {
        "decoder_accuracy": accuracy,
        "budget": budget,
        "measured": True,
        "best_learner": best["learner"],
        "best_oracle_ratio": best["oracle_ratio"],
        "best_ci95": best["ci95"],
        "runs": best["runs"],
        "target": 0.9,
        "min_runs": min_runs,
        "met": bool(best["oracle_ratio"] >= 0.9 and best["runs"] >= min_runs),
        "best_any_runs": {"learner": best_any["learner"], "oracle_ratio": best_any["oracle_ratio"],
                          "ci95": best_any["ci95"], "runs": best_any["runs"]},
        "seed_rules": seed,
        "deep_learners": deep,
    }


def _channels(config: CompareConfig, eeg: EEGChannel | None) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if "binary" in config.channels:
        out["binary"] = {"name": "binary", "accuracies": list(config.accuracies),
                         "deep_accuracies": list(config.deep_accuracies),
                         "rates": "symmetric: false_alarm = miss = 1 - accuracy"}
    if eeg is not None:
        out["eeg"] = eeg.to_dict()
    return out


def _deep_settings(config: CompareConfig, specs: dict[str, LearnerSpec]) -> dict[str, Any]:
    names = [n for n in config.learners if specs[n].family == "deep"]
    if not names:
        return {"learners": [], "rainbow": RAINBOW_MISSING}
    return {
        "learners": names,
        "runs": config.deep_runs,
        "accuracies": list(config.deep_accuracies),
        "algorithms": {a.name: {"library": f"{a.module}.{a.cls}", "action": a.action,
                                "kwargs": {k: v for k, v in a.kwargs.items()}}
                       for a in DEEP_ALGORITHMS.values()
                       if any(n.split("+")[0].split("-")[0] == a.name for n in names)},
        "observation": "features: (distance, tilt, pan) bins in [-1, 1]; *-onehot: one-hot",
        "rainbow": RAINBOW_MISSING,
    }


def run(run_dir: Path | None, config: CompareConfig | None = None, rng_seed: int = 0, *,
        resume: bool = False, advance: Callable[[int], None] | None = None,
        on_total: Callable[[int], None] | None = None,
        engine: Engine | None = None) -> dict[str, Any]:
    """Run the comparison and write ``compare.json`` (and the Fig. 6 plot) into a new directory.

    Every finished part (the two tables, the oracle, each batch of runs) is committed to
    the run's store (``run.sqlite``) as it ends; ``resume=True`` continues a stopped run
    from what it holds and writes the ``compare.json`` the run would have written
    uninterrupted (but ``timing_s``, which counts this process's work).

    Parameters
    ----------
    run_dir : Path or None
        A new or empty directory (:func:`~neurocoach.store.run_dir.new_run_dir`);
        None makes ``runs/learn-compare-<time>``. With ``resume=True``, the stopped run's
        directory.
    config : CompareConfig, optional
        Default: the small preset. Ignored when resuming (the stored one is used).
    rng_seed : int
        The seed of every stream (ignored when resuming: the stored one is used).
    resume : bool
        Continue the run stored in ``run_dir``.
    advance, on_total : callable, optional
        Progress hooks, counted in runs (those read back from the store included).
    engine : Engine, optional
        Where the parts run (:mod:`neurocoach.engine`); default: a
        :class:`~neurocoach.engine.LocalEngine` of ``config.n_jobs`` processes. Every
        part draws from its own streams, so the engine changes no number.

    Returns
    -------
    dict
        What ``compare.json`` holds: ``results`` rows (``learner``, ``decoder_accuracy``,
        ``budget``, ``oracle_ratio``, ``ci95``, ``runs``, and ``success``, ``reward``,
        ``action_space``, ``family``, ``channel``, and for a channel that drops trials
        ``used_share``), ``channels`` (each channel's description; for ``"eeg"`` its
        calibration and measured confusion), ``deep`` (the deep learners' settings),
        ``oracle``, ``grid``, ``fig6``, ``goal``, ``timing_s``, ``engine`` (where it
        ran), and apart from ours ``rng_seed``, ``config``, ``versions``, ``seed_reported``.
    """
    if not resume:
        config = config or CompareConfig.preset("small")
        if not config.learners:
            config = dataclasses.replace(config, learners=default_learners())
    directory, store, config, rng_seed, run_id = run_store.begin_run(
        run_dir, KIND, CompareConfig, RESULTS_FILENAME, resume=resume, config=config,
        rng_seed=rng_seed)
    with store:
        results = _compare(directory, config, rng_seed, _Checkpoints(store, run_id),
                           advance or (lambda k: None), on_total, engine)
        rd.write_json_exclusive(directory / RESULTS_FILENAME, results)
        store.set_status(run_id, "complete")
    logger.info("learn compare: %s written (%s)", directory / RESULTS_FILENAME,
                results["timing_s"])
    return results


def _measured_tables(grid: ThrowGrid, config: CompareConfig, rng_seed: int, engine: Engine,
                     checkpoints: _Checkpoints) -> GridTables:
    saved = checkpoints.load("tables")
    if saved is not None:
        return GridTables(saved["teach"], saved["evaluate"])
    tables = grid_tables(grid, config, rng_seed, engine)
    checkpoints.save("tables", 0, {"teach": tables.teach, "evaluate": tables.evaluate})
    return tables


def _measured_oracle(grid: ThrowGrid, tables: GridTables, config: CompareConfig,
                     rng_seed: int, engine: Engine, checkpoints: _Checkpoints
                     ) -> OracleResult:
    saved = checkpoints.load("oracle")
    if saved is not None:
        return OracleResult(saved["parameters"], saved["success"], saved["search_success"],
                            config.oracle_measure_throws)
    best = oracle(grid, tables, config, rng_seed, engine)
    checkpoints.save("oracle", 0, {"parameters": best.parameters, "success": best.success,
                                   "search_success": best.search_success})
    return best


def _compare(directory: Path, config: CompareConfig, rng_seed: int, checkpoints: _Checkpoints,
             advance: Callable[[int], None], on_total: Callable[[int], None] | None,
             engine: Engine | None = None) -> dict[str, Any]:
    """The comparison of :func:`run`, its finished parts kept in ``checkpoints``."""
    specs = learner_specs(config.grid.dims, (2,) * 18)
    groups = {_group(specs[n]) for n in config.learners}
    # junction learners run on the binary channel only (as _entries makes them)
    junction_runs = (config.junction_runs if "junction" in groups and "binary" in config.channels
                     else 0)
    deep_runs = config.deep_runs if "deep" in groups and "binary" in config.channels else 0
    grid_runs = config.n_runs if "grid" in groups else 0
    if on_total:
        on_total(grid_runs + junction_runs + deep_runs)
    timing: dict[str, float] = {}
    grid = config.grid
    own = engine is None
    engine = LocalEngine(config.n_jobs) if own else engine
    where = engine.describe()
    try:
        t0 = time.perf_counter()
        tables = _measured_tables(grid, config, rng_seed, engine, checkpoints)
        timing["tables"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        best = _measured_oracle(grid, tables, config, rng_seed, engine, checkpoints)
        timing["oracle"] = time.perf_counter() - t0
        winning = tables.evaluate >= tables.evaluate.max(axis=1, keepdims=True) - WINNING_MARGIN
        quantiser = None
        if junction_runs:
            quantiser = calibration_quantiser(
                rng_seed, _CALIBRATION, n_experts=config.calibration_experts,
                throws_per_expert=config.calibration_throws_per_expert)
        eeg = None
        if "eeg" in config.channels and "grid" in groups:
            t0 = time.perf_counter()
            eeg = build_eeg_channel(config.eeg_config, rng_seed, _EEG_CHANNEL)
            timing["eeg_channel"] = time.perf_counter() - t0
        context = _Context(config, rng_seed, tables, winning, quantiser, eeg)
        t0 = time.perf_counter()
        grid_batches = _run_all(context, "grid", grid_runs, config.runs_per_batch, engine,
                                advance, checkpoints)
        timing["grid_learners"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        junction_batches = _run_all(context, "junction", junction_runs,
                                    config.junction_runs_per_batch, engine, advance,
                                    checkpoints)
        timing["junction_learners"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        deep_batches = _run_all(context, "deep", deep_runs, config.deep_runs_per_batch, engine,
                                advance, checkpoints)
        timing["deep_learners"] = time.perf_counter() - t0
    finally:
        if own:
            engine.close()
    collected = _collect(grid_batches + junction_batches + deep_batches)
    rows = _rows(collected, best.success)
    fig6 = _fig6(collected)
    oracle_mean = float(best.success.mean())
    centre = sorted({int(a) for a in action_index(np.array([[-1e-3] * len(grid.dims),
                                                             [1e-3] * len(grid.dims)]),
                                                   "box", grid.dims)})
    results = {
        "experiment": KIND,
        "results": rows,
        "goal": goal_check(rows),
        "oracle": best.to_dict(),
        "reference": {
            "random_grid_action_ratio": float(tables.evaluate.mean() / oracle_mean),
            "best_grid_action_ratio": float(tables.evaluate.max(axis=1).mean() / oracle_mean),
            # what an untrained SAC / TD3 actor (output near 0) snaps to: no aim offset, and
            # the elevation level on either side of the box centre
            "box_centre_actions": {
                f"{np.degrees(grid.parameters([a])[0, 0]):.0f} deg, offsets "
                f"{grid.parameters([a])[0, 1]:g} m / {grid.parameters([a])[0, 2]:g} m":
                float(tables.evaluate[:, a].mean() / oracle_mean) for a in centre},
        },
        "grid": {**grid.to_dict(),
                 "best_action_success": tables.evaluate.max(axis=1).tolist(),
                 "mean_action_success": tables.evaluate.mean(axis=1).tolist(),
                 "teaching_best_success": tables.teach.max(axis=1).tolist()},
        "fig6": {"winning_margin": WINNING_MARGIN, **fig6},
        "channels": _channels(config, eeg),
        "deep": _deep_settings(config, specs),
        "timing_s": timing,
        "engine": where,
        "rng_seed": rng_seed,
        "config": config.to_dict(),
        "versions": rd.versions(),
        "seed_reported": SEED_REPORTED,
    }
    figures = (save_fig6(fig6, directory / FIGURE_FILENAME),
               save_oracle_ratio(results, directory / RATIO_FIGURE_FILENAME))
    results["figures"] = [f.name for f in figures if f is not None]
    return results

