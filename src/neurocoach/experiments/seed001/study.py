"""Seed 001's learning study: finding an observer's freely chosen basket from decoded ErrPs.

**Replay of the seed's own tables** (simulator-free, the primary measure): each robot
action's decoded class is drawn from the seed's transfer matrices (Tables III-IV,
:data:`SEED001_TRANSFER`: row = the basket the robot reached, from the left, relative
to the participant's chosen one; column = decoded class Left-2..Right-2). The learners
see only the calibration matrices (Tables I-II,
:data:`neurocoach.experiments.decode.reported.SEED001_CONFUSION`), never the transfer
matrices they are scored on.

**Simulation** (:mod:`neurocoach.experiments.seed001.simulation`): simulated
observers through the EEG layer; the decoder trained on the first experiment gives
the calibration ``confusion`` the learners may know, its transfer to the freely
chosen basket gives ``transfer_confusion``, and each step's class comes from a
decoded simulated ERP of the basket reached.

Learners (:data:`LEARNERS`): Q-learning as the seed ran it; the fixed robust target
posterior (five classes, or Correct versus error only); the adaptive target learner
of :mod:`neurocoach.learn.basket_adaptive` with information-gain or Thompson actions,
each with four grids of row concentrations (:data:`CONCENTRATION_GRIDS`, from rows that
adapt online to rows held at the calibration). Which candidate is a participant's
``new_learner`` is decided on worlds drawn from that participant's calibration matrix
alone (:mod:`neurocoach.learn.basket_worlds`), never by the score it is judged on;
every candidate is also reported on the replay, so the choice can be checked.

"Finds", for every learner alike: within the step budget (200) the learner commits to
a basket by its own documented stopping test (posterior 0.99 for the posterior
learners; see :class:`~neurocoach.learn.basket_learners.QLearningConfig` for
Q-learning), and the run counts as found when that basket is the chosen one. Steps are
counted to commitment (the budget for a run that never commits). Intervals: Wilson for
shares, binomial order statistics for medians.

:func:`run` writes ``seed001.json`` (``replay``, ``simulation``, ``rng_seed``,
``config``, ``versions``, ``seed_reported``, ``figures``), the Q-value figures (the seed's
Figs. 4-5, for both paths) and ``learners.png`` (every learner's found share and steps
beside the seed's Q-learning numbers) into a fresh directory, after everything is
computed.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from neurocoach._random import keyed_generator, keyed_seed_sequence
from neurocoach._validate import InputError, check_int, check_option
from neurocoach.eeg.evaluation import wilson_interval
from neurocoach.engine import Engine, LocalEngine
from neurocoach.experiments.decode.reported import SEED001_CONFUSION
from neurocoach.experiments.seed001.simulation import (
    SIM_PARTICIPANTS,
    SIM_SIZES,
    PoolDecoder,
    TrainedDecoder,
    load_trained_decoder,
    save_trained_decoder,
    simulate_participant,
)
from neurocoach.learn.basket_adaptive import (
    ACTION_RULES,
    AdaptiveConfig,
    run_target_adaptive,
)
from neurocoach.learn.basket_learners import (
    CLASS_NAMES,
    N_BASKETS,
    LearnerOutcome,
    PosteriorConfig,
    QLearningConfig,
    check_confusion,
    run_q_learning,
    run_target_posterior,
)
from neurocoach.learn.basket_worlds import select_by_worlds
from neurocoach.report.seed001_figures import learner_figure, q_value_figure
from neurocoach.store.run_dir import versions, write_json_exclusive

logger = logging.getLogger(__name__)

__all__ = [
    "ADAPTIVE_LEARNERS",
    "CONCENTRATION_GRIDS",
    "GOAL_P1_SHARE",
    "KIND",
    "LEARNERS",
    "PARTICIPANTS",
    "RESULTS_FILENAME",
    "SEED001_CHOSEN_BASKET",
    "CHOSEN_BASKET_READINGS",
    "SEED001_TRANSFER",
    "SEED_REPORTED",
    "SIZES",
    "Seed001Config",
    "calibration_confusion",
    "median_interval",
    "replay_decoder",
    "replay_participant",
    "run",
    "simulation_participant",
    "transfer_confusion",
    "transfer_derived",
]

KIND = "seed001"
RESULTS_FILENAME = "seed001.json"
LEARNER_FIGURE = "learners.png"
SIZES = ("small", "paper")
PARTICIPANTS = ("P1", "P2")
#: Grids of Dirichlet row concentrations (pseudo-ERPs per action row) for the adaptive
#: learner, from rows that move after tens of decoded ERPs ("adapting") to rows held at
#: the calibration ("fixed": only the position weight and the null reading are learnt
#: online). Every grid keeps the null reading, the guard against committing on a decoder
#: that says nothing (``tests/test_basket_adaptive.py``).
CONCENTRATION_GRIDS: dict[str, tuple[float, ...]] = {
    "adapting": (3.0, 10.0, 30.0, 100.0, 300.0, 1000.0),
    "slow": (30.0, 100.0, 300.0, 1000.0, 1e4),
    "slower": (100.0, 1e3, 1e4),
    "fixed": (1e5,),
}
#: The adaptive learner's candidates, ``target_adaptive_<rule>_<grid>``: each action rule
#: (:data:`~neurocoach.learn.basket_adaptive.ACTION_RULES`) with each concentration grid.
#: Calibration-only worlds pick one per participant and path as its ``new_learner``.
ADAPTIVE_LEARNERS = tuple(f"target_adaptive_{rule}_{grid}" for grid in CONCENTRATION_GRIDS
                          for rule in ACTION_RULES)
#: Learners compared: Q-learning as the seed ran it, the fixed robust target posterior
#: reading all five classes or only Correct versus error, and every candidate of the
#: adaptive learner (:mod:`neurocoach.learn.basket_adaptive`).
LEARNERS = ("q_learning", "target_posterior", "target_posterior_correct_only",
            *ADAPTIVE_LEARNERS)
#: The issue's goal: P1 found in at least this share of runs (and, for P2, more often
#: than Q-learning), each at fewer median steps than Q-learning.
GOAL_P1_SHARE = 0.97

# Seed 001 Tables III (P1) and IV (P2), %, transcribed: rows the basket reached, from the
# left (P1: Left-3, Left-2, Left-1, Correct, Right-1; P2: Correct, Right-1..Right-4),
# columns the decoded class Left-2, Left-1, Correct, Right-1, Right-2.
SEED001_TRANSFER = {
    "P1": [[62.50, 27.50, 5.00, 4.17, 0.83], [28.33, 55.83, 9.17, 5.00, 1.67],
           [4.17, 45.83, 35.00, 13.33, 1.67], [0.00, 3.33, 52.50, 31.67, 12.50],
           [0.00, 0.00, 8.33, 31.67, 60.00]],
    "P2": [[14.17, 25.00, 48.33, 4.17, 8.33], [12.50, 15.83, 45.83, 20.00, 5.83],
           [7.50, 3.33, 23.33, 40.83, 25.00], [6.67, 1.67, 8.33, 41.67, 41.67],
           [12.50, 4.17, 15.00, 24.17, 44.17]],
}
#: The basket each participant chose in the transfer task, 1-based from the left (per
#: the seed's row labels: P1's Correct is the fourth row, P2's the first).
SEED001_CHOSEN_BASKET = {"P1": 4, "P2": 1}
#: The two readings of the seed's chosen baskets (issue 24 item 7). Section III.B says
#: "Participant 1 selected the basket 1, whereas participant 2 selected the basket 4";
#: the labels it gives next ("from left to right baskets": P1 Left-3 .. Right-1, P2
#: Correct .. Right-4), Tables III-IV's rows and its "participant 2 chose the leftmost
#: basket" put P1's choice 4th and P2's 1st. ``labels`` (the default) follows the labels;
#: ``text`` the sentence, for the simulated observers only: the replay draws from the
#: tables, whose rows only the labels' reading can place (P1's Left-3 needs three baskets
#: left of the chosen one).
CHOSEN_BASKET_READINGS = {"labels": SEED001_CHOSEN_BASKET, "text": {"P1": 1, "P2": 4}}
#: Row labels of Tables III-IV.
TRANSFER_ROW_LABELS = {"P1": ("Left-3", "Left-2", "Left-1", "Correct", "Right-1"),
                       "P2": ("Correct", "Right-1", "Right-2", "Right-3", "Right-4")}

SEED_REPORTED: dict = {
    "source": "seed 001, section III.B and Tables III-IV",
    "q_learning": {
        "P1": {"success_share": 0.92, "steps": 70, "steps_text": "usually around 70 steps"},
        "P2": {"success_share": 0.75, "steps": 100,
               "steps_text": "around 100 steps in average"},
    },
    "transfer_correct_detection": {"P1": 0.525, "P2": 0.4833},
    "transfer_text": {"P1": {"left_1": 0.4583, "right_1": 0.3167, "right_1_as_right_2": 0.60,
                             "left_3_as_left_2": 0.625},
                      "P2": {"right_3_as_right_2": 0.4167, "right_4_as_right_2": 0.4417}},
    "q_learning_settings": "epsilon-greedy 10 %, rewards -1 large / -0.5 small error, +1 "
                           "correct, equal initial Q-values; learning rate, discount, step "
                           "budget and convergence test not stated",
}


def _participant(participant: str) -> str:
    return check_option("participant", participant, PARTICIPANTS)


def calibration_confusion(participant: str) -> np.ndarray:
    """Tables I-II as fractions (5, 5), rows normalised: what a learner may know."""
    m = np.asarray(SEED001_CONFUSION[_participant(participant)], dtype=float) / 100.0
    return check_confusion(f"calibration confusion of {participant}", m)


def transfer_confusion(participant: str) -> np.ndarray:
    """Tables III-IV as fractions (5, 5), rows normalised: what the replay draws from."""
    m = np.asarray(SEED001_TRANSFER[_participant(participant)], dtype=float) / 100.0
    return check_confusion(f"transfer confusion of {participant}", m)


def transfer_derived(participant: str) -> dict[str, float]:
    """Cells of Tables III-IV the seed's text quotes, by the chosen-basket labels.

    Returns the fraction of Correct actions decoded Correct and of small errors
    (one basket off) decoded as the same-named class, per side where present.
    """
    m = transfer_confusion(participant)
    c = SEED001_CHOSEN_BASKET[participant] - 1
    out = {"correct": float(m[c, 2])}
    if c - 1 >= 0:
        out["left_1"] = float(m[c - 1, 1])
    if c + 1 < N_BASKETS:
        out["right_1"] = float(m[c + 1, 3])
    return out


def replay_decoder(transfer) -> Callable[[np.ndarray, np.random.Generator], np.ndarray]:
    """A decoder drawing each action's class from its transfer-matrix row.

    Parameters
    ----------
    transfer : array_like, shape (5, 5)
        Row = basket reached (0-4 from the left), column = decoded class; fractions.

    Returns
    -------
    callable
        ``decode(actions (n,), rng) -> classes (n,)``.
    """
    m = check_confusion("transfer confusion", transfer)
    cum = np.cumsum(m, axis=1)
    cum[:, -1] = 1.0

    def decode(actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        u = rng.random(actions.shape[0])
        return np.minimum((u[:, None] >= cum[actions]).sum(axis=1), N_BASKETS - 1)

    return decode


@dataclass(frozen=True)
class Seed001Config:
    """Settings of the study.

    Attributes
    ----------
    runs : int
        Replay runs per participant and learner (small 1000, paper 10000).
    budget : int
        Steps allowed before a run counts as not found.
    q_learning : QLearningConfig
    posterior : PosteriorConfig
        Settings of ``target_posterior``; ``target_posterior_correct_only`` uses the
        same with ``evidence="correct"``.
    adaptive : AdaptiveConfig
        Settings of the ``target_adaptive_<rule>_<grid>`` candidates (the ``action``
        and ``concentrations`` fields are set per candidate, from
        :data:`CONCENTRATION_GRIDS`).
    selection_worlds : int
        Calibration-only worlds (:mod:`neurocoach.learn.basket_worlds`) on which the
        adaptive candidates are compared, per participant and path; the winner is the
        participant's ``new_learner``.
    participants : tuple of str
    simulate : bool
        Run the simulation path through the EEG layer.
    sim_size : {"small", "paper"}
        Size of the simulated experiments (:data:`SIM_SIZES`).
    sim_runs : int
        Learner runs per simulated participant (small 100, paper 1000).
    sim_calibration_trials, sim_transfer_trials : int
        Trials (5 sequences x 10 movements) of the simulated first and transfer
        experiments.
    sim_target : int or None
        Overrides the basket (1-5) every simulated participant chooses; ``None`` keeps
        the seed's choices as ``chosen_baskets`` reads them.
    chosen_baskets : {"labels", "text"}
        Which reading of the seed's chosen baskets the simulated observers take
        (:data:`CHOSEN_BASKET_READINGS`): ``labels`` P1 4, P2 1 (default); ``text`` P1
        1, P2 4. The replay always takes ``labels``.
    decoder_path : str or None
        A five-class detector file (``.skops``, as this study writes) to use for the
        one simulated participant instead of training one; it must take the seed's
        32 channels at 256 Hz.
    """

    runs: int = 1000
    budget: int = 200
    q_learning: QLearningConfig = field(default_factory=QLearningConfig)
    posterior: PosteriorConfig = field(default_factory=PosteriorConfig)
    adaptive: AdaptiveConfig = field(default_factory=AdaptiveConfig)
    selection_worlds: int = 400
    participants: tuple[str, ...] = PARTICIPANTS
    simulate: bool = True
    sim_size: str = "small"
    sim_runs: int = SIM_SIZES["small"]["runs"]
    sim_calibration_trials: int = SIM_SIZES["small"]["calibration_trials"]
    sim_transfer_trials: int = SIM_SIZES["small"]["transfer_trials"]
    sim_target: int | None = None
    chosen_baskets: str = "labels"
    decoder_path: str | None = None

    def __post_init__(self) -> None:
        check_int("runs", self.runs, min_value=1)
        check_int("budget", self.budget, min_value=1)
        check_int("selection_worlds", self.selection_worlds, min_value=1)
        if not self.participants:
            raise InputError("participants must name at least one of 'P1', 'P2'.",
                             parameter="participants")
        for p in self.participants:
            _participant(p)
        if (self.q_learning.budget != self.budget or self.posterior.budget != self.budget
                or self.adaptive.budget != self.budget):
            raise InputError("the learners' budgets must equal the study's budget "
                             f"({self.budget}).")
        check_option("sim_size", self.sim_size, SIZES)
        check_int("sim_runs", self.sim_runs, min_value=1)
        # 10-fold CV needs at least 10 epochs per class: 2 trials give 20
        check_int("sim_calibration_trials", self.sim_calibration_trials, min_value=2)
        check_int("sim_transfer_trials", self.sim_transfer_trials, min_value=1)
        if self.sim_target is not None:
            check_int("sim_target", self.sim_target, min_value=1, max_value=N_BASKETS)
        check_option("chosen_baskets", self.chosen_baskets, tuple(CHOSEN_BASKET_READINGS))
        if self.decoder_path is not None and len(self.participants) != 1:
            raise InputError("participants must name one participant ('P1' or 'P2') when a "
                             "decoder is given: a decoder is one participant's.",
                             parameter="participants")

    @classmethod
    def preset(cls, size: str, runs: int | None = None, **kwargs) -> "Seed001Config":
        """``small`` or ``paper``; ``runs`` overrides the runs of both paths.

        small: 1000 replay runs, simulated experiments of 6 + 4 trials, 100 simulated
        runs, 400 selection worlds. paper: 10000 replay runs, 12 + 12 trials (about 120
        ERPs per basket, as the seed), 1000 simulated runs, 2000 selection worlds.
        """
        check_option("size", size, SIZES)
        both = {} if runs is None else {"runs": runs, "sim_runs": runs}
        return cls(**{**PRESETS[size], **both, **kwargs})

    def as_dict(self) -> dict:
        d = dataclasses.asdict(self)
        d["participants"] = list(self.participants)
        d["finds"] = ("within budget steps the learner commits (posterior >= "
                      "commit_posterior, or Q-learning's patience test); found when the "
                      "committed basket is the chosen one; steps counted to commitment, "
                      "the budget for runs that never commit")
        d["q_learning"]["stopping_test"] = (
            "commit to the greedy action once it has been greedy for `patience` "
            "consecutive steps with a positive Q-value")
        d["adaptive"]["stopping_test"] = (
            "commit to the most probable target once its posterior, summed over the "
            "position weights and concentrations, reaches commit_posterior")
        d["adaptive"]["action"] = "set per learner: info / thompson"
        d["adaptive"]["concentrations"] = "set per learner: concentration_grids"
        d["concentration_grids"] = {k: list(v) for k, v in CONCENTRATION_GRIDS.items()}
        d["simulation_participants"] = SIM_PARTICIPANTS
        return d


PRESETS: dict[str, dict] = {
    # about a minute on 2 cores
    "small": dict(runs=1000, sim_runs=SIM_SIZES["small"]["runs"], selection_worlds=400,
                  sim_size="small",
                  sim_calibration_trials=SIM_SIZES["small"]["calibration_trials"],
                  sim_transfer_trials=SIM_SIZES["small"]["transfer_trials"]),
    # about 120 ERPs per basket, as the seed
    "paper": dict(runs=10000, sim_runs=SIM_SIZES["paper"]["runs"], selection_worlds=2000,
                  sim_size="paper",
                  sim_calibration_trials=SIM_SIZES["paper"]["calibration_trials"],
                  sim_transfer_trials=SIM_SIZES["paper"]["transfer_trials"]),
}
"""The two sizes of the study (:meth:`Seed001Config.preset`)."""


def _learner(name: str, config: Seed001Config, calibration: np.ndarray):
    """``runner(decode, n_runs, rng) -> LearnerOutcome`` told only ``calibration``."""
    if name == "q_learning":
        return lambda dec, n, rng: run_q_learning(dec, n, config.q_learning, rng)
    if name.startswith("target_adaptive_"):
        rule, grid = name[len("target_adaptive_"):].split("_", 1)
        adaptive = dataclasses.replace(config.adaptive, action=rule,
                                       concentrations=CONCENTRATION_GRIDS[grid])
        return lambda dec, n, rng: run_target_adaptive(dec, n, calibration, adaptive, rng)
    post = config.posterior
    if name == "target_posterior_correct_only":
        post = dataclasses.replace(post, evidence="correct")
    return lambda dec, n, rng: run_target_posterior(dec, n, calibration, post, rng)


def _summary(outcome: LearnerOutcome, chosen0: int, budget: int) -> dict:
    found = outcome.found(chosen0)
    n = found.size
    committed = outcome.committed_basket >= 0
    steps = outcome.steps[committed]
    mean = float(steps.mean()) if steps.size else float("nan")
    half = (1.959964 * float(steps.std(ddof=1)) / np.sqrt(steps.size)
            if steps.size > 1 else float("nan"))
    return {
        "success_share": float(found.mean()),
        "success_ci95": list(wilson_interval(int(found.sum()), n)),
        "committed_share": float(committed.mean()),
        "median_steps": float(np.median(outcome.steps)),
        "median_steps_ci95": list(median_interval(outcome.steps)),
        "mean_steps_committed": mean,
        "mean_steps_committed_ci95": [mean - half, mean + half],
        "committed_basket_counts": np.bincount(outcome.committed_basket + 1,
                                               minlength=N_BASKETS + 1)[1:].tolist(),
        "uncommitted_runs": int((~committed).sum()),
        "runs": int(n),
        "budget": int(budget),
    }


def median_interval(values, z: float = 1.959964) -> tuple[float, float]:
    """Distribution-free 95 % interval of the median (binomial order statistics).

    Parameters
    ----------
    values : array_like, shape (n,)

    Returns
    -------
    (low, high) : order statistics ``j`` and ``k`` with ``j, k = n/2 -+ z sqrt(n)/2``.
    """
    v = np.sort(np.asarray(values, dtype=float))
    n = v.size
    if n == 0:
        raise InputError("median_interval needs at least one value.")
    half = z * np.sqrt(n) / 2.0
    lo = int(np.clip(np.floor(n / 2.0 - half), 0, n - 1))
    hi = int(np.clip(np.ceil(n / 2.0 + half), 0, n - 1))
    return float(v[lo]), float(v[hi])


def _select(calibration: np.ndarray, config: Seed001Config, seed: np.random.SeedSequence
            ) -> dict:
    """Compare the adaptive candidates on calibration-only worlds."""
    candidates = [(name, _learner(name, config, calibration)) for name in ADAPTIVE_LEARNERS]
    best, scores = select_by_worlds(calibration, candidates, config.selection_worlds,
                                    np.random.default_rng(seed))
    return {"chosen": best, "scores": scores, "n_worlds": config.selection_worlds,
            "note": "worlds drawn from the calibration matrix alone "
                    "(neurocoach.learn.basket_worlds); the transfer matrix is never seen"}


def _run_learners(decoder_factory: Callable[[int, np.random.Generator], Callable],
                  calibration: np.ndarray, chosen0: int, n_runs: int, config: Seed001Config,
                  key: tuple[int, ...], rng_seed: int, advance: Callable[[int], None]
                  ) -> tuple[dict, dict]:
    """Every learner on one participant; learner ``j`` draws from ``key + (j,)``."""
    learners, outcomes = {}, {}
    for j, name in enumerate(LEARNERS):
        rng = keyed_generator(rng_seed, *key, j)
        decode = decoder_factory(n_runs, rng)
        outcome = _learner(name, config, calibration)(decode, n_runs, rng)
        outcomes[name] = outcome
        learners[name] = _summary(outcome, chosen0, config.budget)
        if hasattr(decode, "reused"):
            learners[name]["pool_reshuffles"] = int(decode.reused)
        advance(1)
    return learners, outcomes


def _goal(learners: dict, new: str, participant: str) -> dict:
    """The issue's goal for ``new`` against Q-learning, computed from the numbers."""
    q, r = learners["q_learning"], learners[new]
    fewer = r["median_steps"] < q["median_steps"]
    if participant == "P1":
        met = r["success_share"] >= GOAL_P1_SHARE and fewer
        test = f"success_share >= {GOAL_P1_SHARE} and median_steps < Q-learning's"
    else:
        met = r["success_share"] > q["success_share"] and fewer
        test = "success_share > Q-learning's and median_steps < Q-learning's"
    return {"learner": new, "test": test, "met": bool(met)}


def replay_participant(participant: str, config: Seed001Config, rng_seed: int,
                       advance: Callable[[int], None] | None = None,
                       ) -> tuple[dict, dict[str, LearnerOutcome]]:
    """Replay every learner on one participant's transfer table.

    Parameters
    ----------
    participant : {"P1", "P2"}
    config : Seed001Config
    rng_seed : int
        Root seed; learner ``j`` of participant ``i`` draws from
        ``SeedSequence(rng_seed, spawn_key=(1, i, j))``, the selection worlds from
        ``(4, 0, i)``.
    advance : callable, optional
        Progress: ``advance(1)`` after each learner, ``advance(SELECTION_STEPS)`` after
        the selection (:func:`progress_total` counts them).

    Returns
    -------
    summary : dict
        ``chosen_basket`` (1-based), ``learners`` -> per-learner summary,
        ``selection``, ``new_learner``, ``goal``.
    outcomes : dict of LearnerOutcome
    """
    _participant(participant)
    decode = replay_decoder(transfer_confusion(participant))
    calibration = calibration_confusion(participant)
    chosen0 = SEED001_CHOSEN_BASKET[participant] - 1
    i = PARTICIPANTS.index(participant)
    advance = advance or (lambda k: None)
    learners, outcomes = _run_learners(lambda n, rng: decode, calibration, chosen0,
                                       config.runs, config, (1, i), rng_seed, advance)
    selection = _select(calibration, config,
                        keyed_seed_sequence(rng_seed, 4, 0, i))
    advance(SELECTION_STEPS)
    for name, r in learners.items():
        logger.info("replay %s %s: found %.3f", participant, name, r["success_share"])
    return {"chosen_basket": chosen0 + 1,
            "chosen_basket_reading": "labels (the tables' rows; see "
                                     "CHOSEN_BASKET_READINGS: the text's reading cannot "
                                     "place the rows)",
            "transfer_row_labels": list(TRANSFER_ROW_LABELS[participant]),
            "learners": learners, "selection": selection,
            "new_learner": selection["chosen"],
            "goal": _goal(learners, selection["chosen"], participant)}, outcomes


def simulation_participant(participant: str, config: Seed001Config, rng_seed: int,
                           advance: Callable[[int], None] | None = None,
                           ) -> tuple[dict, dict[str, LearnerOutcome], TrainedDecoder]:
    """The whole pipeline on one simulated observer, then every learner on its pool.

    Learners know only the simulated calibration ``confusion`` (10-fold CV of the
    first experiment); each step's class comes from decoding a simulated transfer
    ERP of the basket reached (:class:`~neurocoach.experiments.seed001.simulation.PoolDecoder`).
    Learner ``j`` of participant ``i`` draws from ``SeedSequence(rng_seed,
    spawn_key=(3, i, j))``; the selection worlds from ``(4, 1, i)``.

    Returns the summary, the learners' outcomes and the decoder used (trained here,
    or loaded from ``config.decoder_path``). ``advance(k)``, where given, reports
    progress in the units of :func:`progress_total`.
    """
    _participant(participant)
    advance = advance or (lambda k: None)
    i = PARTICIPANTS.index(participant)
    given = (None if config.decoder_path is None
             else load_trained_decoder(config.decoder_path))
    target = (CHOSEN_BASKET_READINGS[config.chosen_baskets][participant]
              if config.sim_target is None else config.sim_target)
    sim = simulate_participant(participant, config.sim_size, rng_seed,
                               chosen_basket=target,
                               calibration_trials=config.sim_calibration_trials,
                               transfer_trials=config.sim_transfer_trials, decoder=given)
    advance(SIMULATION_STEPS)
    chosen0 = sim["chosen_basket"] - 1
    pools = sim["pools"]
    learners, outcomes = _run_learners(lambda n, rng: PoolDecoder(pools, n, rng),
                                       sim["confusion"], chosen0, config.sim_runs, config,
                                       (3, i), rng_seed, advance)
    selection = _select(sim["confusion"], config,
                        keyed_seed_sequence(rng_seed, 4, 1, i))
    advance(SELECTION_STEPS)
    summary = {k: v for k, v in sim.items() if k not in ("pools", "decoder")}
    summary["confusion"] = np.asarray(sim["confusion"]).tolist()
    summary["transfer_confusion"] = np.asarray(sim["transfer_confusion"]).tolist()
    summary["pool_sizes"] = [int(p.size) for p in pools]
    summary.update(learners=learners, selection=selection, new_learner=selection["chosen"],
                   goal=_goal(learners, selection["chosen"], participant))
    return summary, outcomes, sim["decoder"]


#: Progress units of the adaptive learner's selection and of the simulated observer's
#: EEG, decoder and pools, against one per learner: their times over a learner's mean at
#: the small size (2 cores, 2026-12-24: a learner 0.05-3.6 s, mean about 0.5 s; the
#: selection 2.5-8.9 s; the simulated observer 15-17 s; 76 s in all).
SELECTION_STEPS = 10
SIMULATION_STEPS = 30


def progress_total(config: Seed001Config) -> int:
    """The progress units of :func:`run`: per participant each learner (one each) and the
    selection (:data:`SELECTION_STEPS`), on the replay and (with ``simulate``) on the
    simulated observer, whose EEG counts :data:`SIMULATION_STEPS`."""
    per_path = len(LEARNERS) + SELECTION_STEPS
    return len(config.participants) * (
        per_path + (per_path + SIMULATION_STEPS if config.simulate else 0))


def _part_units(kind: str) -> int:
    """The progress units of one participant's replay or simulation."""
    return len(LEARNERS) + SELECTION_STEPS + (SIMULATION_STEPS if kind == "simulation" else 0)


def participant_part(kind: str, participant: str, config: Seed001Config, rng_seed: int,
                     advance: Callable[[int], None] | None = None,
                     ) -> tuple[dict, LearnerOutcome, TrainedDecoder | None]:
    """One participant's ``"replay"`` or ``"simulation"``: the job an engine runs.

    Returns its summary (for the replay with the two confusion tables), its Q-learning
    outcome (the figures') and, for the simulation, the decoder it used.
    """
    if kind == "replay":
        summary, outcomes = replay_participant(participant, config, rng_seed, advance)
        summary["calibration_confusion"] = calibration_confusion(participant).tolist()
        summary["transfer_confusion"] = transfer_confusion(participant).tolist()
        return summary, outcomes["q_learning"], None
    summary, outcomes, decoder = simulation_participant(participant, config, rng_seed,
                                                        advance)
    return summary, outcomes["q_learning"], decoder


def run(run_dir: Path, config: Seed001Config, rng_seed: int, *,
        advance: Callable[[int], None] | None = None,
        engine: Engine | None = None) -> dict:
    """Run the replay and the simulation, write ``seed001.json`` and the figures.

    ``run_dir`` must exist (see :func:`neurocoach.store.run_dir.new_run_dir`).
    Everything is computed before anything is written; the figures come next and the
    JSON last and whole, so a failure leaves no results file. ``advance(k)``, where given,
    reports progress in the units of :func:`progress_total`. ``engine`` says where each
    participant's replay and simulation run (:mod:`neurocoach.engine`; default here, one
    after another); each draws from its own streams, so the engine changes no number.
    """
    run_dir = Path(run_dir)
    rng_seed = check_int("rng_seed", rng_seed, min_value=0)
    if (run_dir / RESULTS_FILENAME).exists():
        raise InputError(f"{run_dir / RESULTS_FILENAME} already exists; it is never "
                         "overwritten.")
    engine = engine or LocalEngine(1)
    parts = [(kind, p) for p in config.participants
             for kind in (("replay", "simulation") if config.simulate else ("replay",))]
    jobs = [(kind, p, config, rng_seed, advance if engine.in_process else None)
            for kind, p in parts]
    replay, replay_q, sim, sim_q, decoders = {}, {}, {}, {}, {}
    with closing(engine.imap(participant_part, jobs)) as done:  # a failure cancels the rest
        for (kind, p), (summary, q_outcome, decoder) in zip(parts, done):
            if not engine.in_process and advance is not None:
                advance(_part_units(kind))
            if kind == "replay":
                replay[p], replay_q[p] = summary, q_outcome
            else:
                sim[p], sim_q[p], decoders[p] = summary, q_outcome, decoder
    figures, sim_figures = {}, {}
    for p in config.participants:
        n = 4 if p == "P1" else 5
        figures[p] = q_value_figure(run_dir / f"fig{n}_q_values_{p}.png",
                               f"Q-learning on the replay of the seed's table, {p}",
                               replay_q[p], replay[p]["chosen_basket"] - 1)
        if config.simulate:
            sim_figures[p] = q_value_figure(
                run_dir / f"sim_fig{n}_q_values_{p}.png",
                f"Q-learning on simulated observer {p} (EEG layer)", sim_q[p],
                sim[p]["chosen_basket"] - 1)
            if config.decoder_path is None:  # reusable with --decoder
                sim[p]["decoder_file"] = save_trained_decoder(
                    run_dir / f"decoder_{p}.skops", decoders[p]).name
    simulation = {"built": bool(config.simulate), "participants": sim, "figures": sim_figures,
                  "classes": list(CLASS_NAMES),
                  "note": ("simulated observers through the EEG layer: the seed's protocol, "
                           "AdaBoost over functional trees trained on the first experiment "
                           "(confusion = its 10-fold CV), kept for the transfer to a freely "
                           "chosen basket (transfer_confusion); each step's class is drawn "
                           "without reuse from the decoded transfer epochs of the basket "
                           "reached" if config.simulate else "not run (simulate=False)")}
    results = {
        "replay": {"participants": replay, "figures": figures, "classes": list(CLASS_NAMES),
                   "note": "decoded classes drawn from the seed's Tables III-IV; learners "
                           "use only Tables I-II"},
        "simulation": simulation,
        "rng_seed": rng_seed,
        "config": config.as_dict(),
        "versions": versions(),
        "engine": engine.describe(),
        "seed_reported": SEED_REPORTED,
    }
    results["figures"] = [name for name in (learner_figure(run_dir / LEARNER_FIGURE, results),)
                          if name is not None]
    write_json_exclusive(run_dir / RESULTS_FILENAME, results)
    return results
