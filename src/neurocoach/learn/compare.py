"""A fair comparison of learners on the same trials: common random numbers.

Learners choose different actions, so they cannot literally share a reward stream.
What they share is the world's randomness, keyed by what happened rather than by when:

* The outcome of throw ``t`` of action ``a`` in state ``s`` of run ``r`` -- whether it went
  in, and the uniform draw that decides whether the decoder gets it wrong -- is element
  ``t`` of the stream keyed ``(kind, r, s, a)`` (:class:`TableWorld`; the physics world of
  the junction cells keys each throw by ``(kind, r, s, a, t)`` directly). Two learners
  that throw ``a`` in ``s`` for the ``t``-th time see the same throw and the same decoder
  error, whatever they did before; a learner's choices cannot change what any throw does.
* The decoder is a *channel* fed with that draw: the binary channel
  (:class:`BinaryChannel`, :func:`~neurocoach.learn.noisy_rewards.decode_outcomes`), so at
  every decoder accuracy the same throws are decoded, and a better decoder's errors are
  a subset of a worse one's; or any object with the same attributes, such as the
  simulated EEG and detectors of the closed loop
  (:class:`neurocoach.bci.eeg_channel.EEGChannel`), whose ``decode`` may also
  mark a trial *unused* (seed 000: no ERD/ERS detected, the ErrP is not analysed). An
  unused trial costs the person's time (it counts in the budget) and teaches nothing:
  the learner is not updated for that row.
* A learner's own randomness (exploration, ties) comes from the stream keyed
  ``(learner kind, crc32(learner name), accuracy index, batch)``, independent of the
  world. Runs are processed in batches: one learner object holds the rows
  ``(run, state)`` of a batch of runs (they are independent, and its arrays are then
  large enough for numpy to pay), so a learner's draws depend on the batch size, which
  the config records; the world's do not.

Each batch steps all rows together: trial ``t`` of every state, then trial ``t + 1``. After
``b`` trials per state, for each budget ``b``, the learner *plans* one action per state,
and the plan is scored by an evaluator that measures the planned throw on fresh throws
(throws no learner ever saw, from their own streams). A run's score is the planned
throws' mean success over the oracle's (:func:`oracle_ratio`); rows report the mean over
runs and a 95 % Student-t interval.

Learners that drive their own training loop (Stable-Baselines3 agents,
:mod:`neurocoach.learn.deep_sb3`) have ``drives_itself = True`` and a method
``drive(trial, budgets, rng) -> {budget: plan}``; they call ``trial(rows, actions) ->
(observed, used)`` for their throws, which draws from the same keyed tapes through the
same channel, so they see exactly the trials a lockstep learner choosing the same
actions would see. They run after the lockstep learners of a batch.

The module is generic: worlds and evaluators are anything with the methods of
:class:`TableWorld` and :class:`TableEvaluator`.
"""

from __future__ import annotations

import json
import logging
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

from neurocoach._random import keyed_generator
from neurocoach._validate import InputError, check_float, check_int
from neurocoach.learn.noisy_rewards import (
    REWARD_MODELS,
    RewardModel,
    channel_rates,
    decode_outcomes,
    make_reward_model,
)

logger = logging.getLogger(__name__)

__all__ = [
    "TableWorld",
    "TableEvaluator",
    "BinaryChannel",
    "LearnerSpec",
    "LearnerRun",
    "as_channel",
    "run_learners",
    "runs_to_arrays",
    "runs_from_arrays",
    "oracle_ratio",
    "mean_and_ci95",
]


class TableWorld:
    """Throw outcomes from success probabilities, on keyed tapes, for a batch of runs.

    The learners see the runs of a batch as one table of ``n_rows = len(runs) * n_states``
    independent rows; row ``i`` is state ``i % n_states`` of run ``runs[i // n_states]``.

    Parameters
    ----------
    success_probability : ndarray of shape (n_states, n_actions)
        Each action's probability of going in (measured by physics).
    rng_seed, kind : int
        The seed and the key of the world's streams.
    max_trials : int
        Length of every tape: the most times one action can be thrown in one state.
    runs : sequence of int
        The runs of the batch.

    Notes
    -----
    The tape of ``(run, state, action)`` is the stream keyed ``(kind, run, state, action)``
    drawn as ``random((max_trials, 2))``: column 0 decides the outcome (success when below
    the action's probability), column 1 the decoder's error. Element ``t`` is the same
    for any ``max_trials > t``. Tapes are held as float32 (their resolution, 2**-24,
    is far below any probability measured here).
    """

    def __init__(self, success_probability, rng_seed: int, kind: int, max_trials: int,
                 runs) -> None:
        p = np.asarray(success_probability, dtype=float)
        if p.ndim != 2 or not np.all((p >= 0) & (p <= 1)):
            raise InputError("success_probability must be a 2-D array of probabilities.")
        self.success_probability = p
        self.n_states, self.n_actions = p.shape
        self.runs = tuple(check_int("runs[i]", r, min_value=0) for r in runs)
        if not self.runs:
            raise InputError("runs must name at least one run; got ().")
        self.n_rows = len(self.runs) * self.n_states
        self.max_trials = check_int("max_trials", max_trials, min_value=1)
        self._tapes = np.empty((len(self.runs), self.n_states, self.n_actions,
                                self.max_trials, 2), dtype=np.float32)
        for i, run in enumerate(self.runs):
            for s in range(self.n_states):
                for a in range(self.n_actions):
                    self._tapes[i, s, a] = keyed_generator(rng_seed, kind, run, s, a).random(
                        (self.max_trials, 2))

    def row_state(self, rows) -> np.ndarray:
        """The state of each row."""
        return np.asarray(rows) % self.n_states

    def outcomes(self, rows, actions, occurrence) -> tuple[np.ndarray, np.ndarray]:
        """True outcomes and decoder-error draws of throws, each shape (n,).

        Parameters
        ----------
        rows, actions : ndarray of int, shape (n,)
        occurrence : ndarray of int, shape (n,)
            How many times each action was already thrown in its row (``t``).
        """
        occurrence = np.asarray(occurrence)
        if np.any(occurrence >= self.max_trials):
            raise InputError(f"an action was thrown more than max_trials={self.max_trials} times.")
        rows = np.asarray(rows)
        run, state = np.divmod(rows, self.n_states)
        draws = self._tapes[run, state, actions, occurrence].astype(float)
        success = draws[:, 0] < self.success_probability[state, actions]
        return success, draws[:, 1]


class TableEvaluator:
    """Scores planned actions by success rates measured on fresh throws.

    Parameters
    ----------
    success_probability : ndarray of shape (n_states, n_actions)
        Measured independently of the :class:`TableWorld`'s table.
    """

    def __init__(self, success_probability) -> None:
        self.success_probability = np.asarray(success_probability, dtype=float)

    def __call__(self, rows, actions) -> np.ndarray:
        state = np.asarray(rows) % self.success_probability.shape[0]
        return self.success_probability[state, np.asarray(actions)]


class _Occurrences:
    """Per-(row, action) throw counter: dense for small action spaces, else a dict."""

    def __init__(self, n_rows: int, n_actions: int) -> None:
        self._dense = np.zeros((n_rows, n_actions), dtype=np.int64) if (
            n_rows * n_actions <= 10**7) else None
        self._sparse: dict[tuple[int, int], int] = {}

    def take(self, rows, actions) -> np.ndarray:
        if self._dense is not None:
            t = self._dense[rows, actions].copy()
            self._dense[rows, actions] += 1
            return t
        out = np.empty(len(rows), dtype=np.int64)
        for i, key in enumerate(zip(rows.tolist(), actions.tolist())):
            out[i] = self._sparse.get(key, 0)
            self._sparse[key] = out[i] + 1
        return out


class BinaryChannel:
    """The symmetric binary channel of a balanced accuracy: every trial is used.

    Parameters
    ----------
    accuracy : float
        Balanced accuracy in (0.5, 1]; ``e+ = e- = 1 - accuracy``.

    Attributes
    ----------
    name : str
        ``"binary"`` (the rows' ``channel``).
    accuracy : float
        The rows' ``decoder_accuracy``.
    false_alarm, miss : float
        ``e+`` (a success decoded as a failure) and ``e-`` (a failure decoded as a
        success), given to the reward models.
    drops_trials : bool
        False: :meth:`decode` never marks a trial unused.
    """

    name = "binary"
    drops_trials = False

    def __init__(self, accuracy: float) -> None:
        self.accuracy = check_float("accuracy", accuracy, min_value=0.5, max_value=1.0,
                                    min_inclusive=False)
        self.false_alarm, self.miss = channel_rates(self.accuracy)

    def decode(self, success, error_draw) -> tuple[np.ndarray, np.ndarray]:
        """Decoded outcomes and whether each trial is used, each bool of shape (n,).

        Parameters
        ----------
        success : ndarray of bool, shape (n,)
            True outcomes.
        error_draw : ndarray of float, shape (n,)
            The trials' uniform decoder-error draws.
        """
        observed = decode_outcomes(success, error_draw, self.false_alarm, self.miss)
        return observed, np.ones(observed.shape, dtype=bool)

    def __repr__(self) -> str:
        return f"BinaryChannel(accuracy={self.accuracy:g})"


def as_channel(channel):
    """A channel object from a balanced accuracy (a float) or a channel (returned as is)."""
    if isinstance(channel, (int, float, np.floating, np.integer)):
        return BinaryChannel(float(channel))
    for attr in ("name", "accuracy", "false_alarm", "miss", "drops_trials", "decode"):
        if not hasattr(channel, attr):
            raise InputError(f"a channel must be a balanced accuracy or have {attr!r}; "
                             f"got {channel!r}.")
    return channel


@dataclass(frozen=True)
class LearnerSpec:
    """A learner of the comparison.

    Parameters
    ----------
    name : str
        The row's name, e.g. ``"thompson+posterior"``.
    make : callable
        ``make(n_rows, reward_model) -> learner`` with ``select(states, rng)``,
        ``update(states, actions, observed, rng)`` and ``plan(rng)``.
    reward : {"raw", "surrogate", "posterior"}
        The reward model it is given.
    action_space : str
        ``"grid"`` or ``"junction"``.
    family : {"table", "deep"}, default "table"
        ``"deep"``: a Stable-Baselines3 agent (slow: the comparison gives it its own,
        smaller number of runs).
    """

    name: str
    make: Callable[[int, RewardModel], object]
    reward: str = "raw"
    action_space: str = "grid"
    family: str = "table"

    def __post_init__(self) -> None:
        if self.reward not in REWARD_MODELS:
            raise InputError(f"reward must be one of {REWARD_MODELS}; got {self.reward!r}.")
        if self.family not in ("table", "deep"):
            raise InputError(f"family must be 'table' or 'deep'; got {self.family!r}.")

    @property
    def key(self) -> int:
        """A stable number for the learner's stream key."""
        return zlib.crc32(self.name.encode())


@dataclass
class LearnerRun:
    """What one learner did in one batch of runs at one decoder accuracy.

    Attributes
    ----------
    spec : LearnerSpec
    accuracy : float
        The channel's balanced accuracy.
    planned_success : dict of int to ndarray of shape (n_runs, n_states)
        For each budget, the planned throw's measured success in each run and state.
    winning_share : ndarray of shape (n_runs, max_budget) or None
        Per run of the batch, the share of its states whose trial-``t`` action was a
        winning action.
    channel : str
        The channel's name (``"binary"``, ``"eeg"``).
    used_share : float
        Share of the trials the channel let the learner learn from (1 for the binary one).
    """

    spec: LearnerSpec
    accuracy: float
    planned_success: dict[int, np.ndarray]
    winning_share: np.ndarray | None
    channel: str = "binary"
    used_share: float = 1.0


def runs_to_arrays(records: Sequence[LearnerRun]) -> dict[str, np.ndarray]:
    """A batch's :class:`LearnerRun` records as plain arrays (a checkpoint; no pickle).

    ``"meta"`` is a 0-d string array holding, per record, its learner's name, channel,
    accuracy, used share, budgets and whether it has a winning share, as JSON; then
    ``"r{i}_planned_{budget}"`` and ``"r{i}_winning"``. Floats survive exactly (JSON
    writes the shortest repr that reads back the same double).
    """
    meta, arrays = [], {}
    for i, record in enumerate(records):
        meta.append({"learner": record.spec.name, "channel": record.channel,
                     "accuracy": float(record.accuracy), "used_share": float(record.used_share),
                     "budgets": sorted(int(b) for b in record.planned_success),
                     "winning": record.winning_share is not None})
        for b, planned in record.planned_success.items():
            arrays[f"r{i}_planned_{int(b)}"] = np.asarray(planned, dtype=float)
        if record.winning_share is not None:
            arrays[f"r{i}_winning"] = np.asarray(record.winning_share, dtype=float)
    arrays["meta"] = np.array(json.dumps(meta))
    return arrays


def runs_from_arrays(arrays: dict[str, np.ndarray], specs: dict[str, LearnerSpec]
                     ) -> list[LearnerRun]:
    """The records :func:`runs_to_arrays` wrote, their specs looked up by name in ``specs``."""
    records = []
    for i, item in enumerate(json.loads(str(arrays["meta"]))):
        records.append(LearnerRun(
            specs[item["learner"]], item["accuracy"],
            {b: arrays[f"r{i}_planned_{b}"] for b in item["budgets"]},
            arrays[f"r{i}_winning"] if item["winning"] else None,
            item["channel"], item["used_share"]))
    return records


def run_learners(entries: Sequence[tuple], world, evaluator, *,
                 batch: int, budgets: Sequence[int], rng_seed: int, learner_kind: int,
                 winning: np.ndarray | None = None) -> list[LearnerRun]:
    """Run learners in lockstep over one batch of runs.

    All learners throw trial ``t`` of every row before any throws trial ``t + 1``, so a
    world that flies throws through physics flies them together; the outcomes do not
    depend on this order (they are keyed by run, state, action and ``t``). Learners
    that drive themselves (``drives_itself``) run after, one at a time.

    Parameters
    ----------
    entries : sequence of (LearnerSpec, channel, int)
        Each learner with its decoder channel -- a balanced accuracy in (0.5, 1] (the
        symmetric :class:`BinaryChannel`) or a channel object -- and the channel's
        index (part of the learner's stream key).
    world : TableWorld or alike
        ``n_rows``, ``n_states``, ``n_actions`` and ``outcomes(rows, actions, occurrence)``.
    evaluator : callable
        ``evaluator(rows, actions) -> success`` on fresh throws.
    batch : int
        The batch's index (part of every learner's stream key).
    budgets : sequence of int
        Trials per state after which the plan is scored.
    rng_seed, learner_kind : int
        Seed and key of the learners' streams.
    winning : ndarray of bool, shape (n_states, n_actions), optional
        The winning actions (for the Fig. 6 curve).

    Returns
    -------
    list of LearnerRun
        One per entry, in order.
    """
    budgets = sorted({check_int("budget", b, min_value=1) for b in budgets})
    rows = np.arange(world.n_rows)
    n_runs = world.n_rows // world.n_states
    state = rows % world.n_states
    lockstep, driven, records = [], [], []
    for spec, channel, index in entries:
        channel = as_channel(channel)
        learner = spec.make(world.n_rows, make_reward_model(spec.reward, channel.false_alarm,
                                                            channel.miss))
        rng = keyed_generator(rng_seed, learner_kind, spec.key, index, batch)
        share = None if winning is None else np.zeros((n_runs, budgets[-1]))
        record = LearnerRun(spec, float(channel.accuracy), {}, share, channel.name)
        records.append(record)
        item = (learner, rng, _Occurrences(world.n_rows, world.n_actions), channel, record)
        if getattr(learner, "drives_itself", False):
            if channel.drops_trials:
                raise InputError(
                    f"learner {spec.name!r} drives its own training and cannot leave a trial "
                    f"out; the {channel.name!r} channel marks trials unused. Use a binary "
                    "channel for it.")
            driven.append(item)
        else:
            lockstep.append(item)
    used_count = np.zeros(len(lockstep))
    for t in range(budgets[-1] if lockstep else 0):
        actions = [np.asarray(learner.select(rows, rng), dtype=np.int64)
                   for learner, rng, *_ in lockstep]
        occurrence = [counter.take(rows, a) for (_, _, counter, _, _), a in zip(lockstep, actions)]
        success, error_draw = world.outcomes(np.tile(rows, len(lockstep)),
                                             np.concatenate(actions), np.concatenate(occurrence))
        for i, (learner, rng, _, channel, record) in enumerate(lockstep):
            part = slice(i * len(rows), (i + 1) * len(rows))
            observed, used = channel.decode(success[part], error_draw[part])
            used_count[i] += used.sum()
            if used.all():
                learner.update(rows, actions[i], observed, rng)
            elif used.any():
                learner.update(rows[used], actions[i][used], observed[used], rng)
            if record.winning_share is not None:
                record.winning_share[:, t] = winning[state, actions[i]].reshape(
                    n_runs, world.n_states).mean(axis=1)
            if t + 1 in budgets:
                plan = np.asarray(learner.plan(rng), dtype=np.int64)
                record.planned_success[t + 1] = np.asarray(
                    evaluator(rows, plan), dtype=float).reshape(n_runs, world.n_states)
    for i, (*_, record) in enumerate(lockstep):
        record.used_share = float(used_count[i] / (world.n_rows * budgets[-1]))
    for learner, rng, counter, channel, record in driven:
        plans = learner.drive(_TrialFeed(world, counter, channel, budgets[-1], winning,
                                         record.winning_share), budgets, rng)
        for b in budgets:
            plan = np.asarray(plans[b], dtype=np.int64)
            record.planned_success[b] = np.asarray(
                evaluator(rows, plan), dtype=float).reshape(n_runs, world.n_states)
        if record.winning_share is not None:
            record.winning_share /= world.n_states
    return records


class _TrialFeed:
    """``trial(rows, actions) -> (observed, used)`` for a learner that drives itself.

    Draws throw ``t`` of each (row, action) from the world's keyed tapes and decodes it
    through the channel, as the lockstep loop does; refuses a row's trial past
    ``max_trials`` (the largest budget), and adds each trial's winning indicator to
    ``share[run, t]`` (the row's run in the batch and trial number), for the Fig. 6 curve.
    """

    def __init__(self, world, counter: _Occurrences, channel, max_trials: int,
                 winning: np.ndarray | None, share: np.ndarray | None) -> None:
        self.world, self.counter, self.channel = world, counter, channel
        self.max_trials = max_trials
        self.winning, self.share = winning, share
        self.trials_per_row = np.zeros(world.n_rows, dtype=np.int64)

    def __call__(self, rows, actions) -> tuple[np.ndarray, np.ndarray]:
        rows = np.atleast_1d(np.asarray(rows, dtype=np.int64))
        actions = np.atleast_1d(np.asarray(actions, dtype=np.int64))
        t = self.trials_per_row[rows]
        if np.any(t >= self.max_trials):
            raise RuntimeError(f"a learner asked for more than {self.max_trials} trials in a "
                               "row (its largest budget).")
        self.trials_per_row[rows] += 1
        success, error_draw = self.world.outcomes(rows, actions, self.counter.take(rows, actions))
        if self.share is not None:
            n_states = self.world.n_states
            np.add.at(self.share, (rows // n_states, t), self.winning[rows % n_states, actions])
        return self.channel.decode(success, error_draw)


def oracle_ratio(planned_success, oracle_success) -> np.ndarray:
    """Each run's mean planned success over the oracle's mean success.

    Parameters
    ----------
    planned_success : ndarray of shape (n_runs, n_states)
    oracle_success : ndarray of shape (n_states,)

    Returns
    -------
    ndarray of shape (n_runs,)
    """
    planned = np.atleast_2d(np.asarray(planned_success, dtype=float))
    oracle = np.asarray(oracle_success, dtype=float)
    if planned.shape[1] != oracle.shape[0] or oracle.sum() <= 0:
        raise InputError("planned_success must be (n_runs, n_states) and the oracle positive.")
    return planned.sum(axis=1) / oracle.sum()


def mean_and_ci95(values, *, n_resamples: int = 9999) -> tuple[float, tuple[float, float]]:
    """Mean and 95 % percentile-bootstrap interval of per-run values (a point for one run).

    scipy's :func:`scipy.stats.bootstrap` (``method="percentile"``, seeded: the same
    values give the same interval). A percentile interval lies within the values' range,
    so the interval of a ratio of successes is never negative, where a Student-t
    interval of a few runs that mostly score 0 is (issue 25: [-0.017, 0.162]).

    Parameters
    ----------
    values : array-like of shape (n_runs,)
    n_resamples : int

    Returns
    -------
    mean : float
    (low, high) : tuple of float
    """
    v = np.asarray(values, dtype=float)
    mean = float(v.mean())
    if len(v) < 2 or np.all(v == v[0]):
        return mean, (mean, mean)
    result = stats.bootstrap((v,), np.mean, n_resamples=n_resamples, method="percentile",
                             vectorized=True, rng=np.random.default_rng(0))
    low, high = result.confidence_interval
    return mean, (float(low), float(high))
