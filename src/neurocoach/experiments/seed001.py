"""Seed 001's learning study: finding an observer's freely chosen basket from decoded ErrPs.

**Replay of the seed's own tables** (simulator-free, the primary measure): each robot
action's decoded class is drawn from the seed's transfer matrices (Tables III-IV,
:data:`SEED001_TRANSFER`: row = the basket the robot reached, from the left, relative
to the participant's chosen one; column = decoded class Left-2..Right-2). The learners
see only the calibration matrices (Tables I-II,
:data:`neurocoach.experiments.decode_reported.SEED001_CONFUSION`), never the transfer
matrices they are scored on.

"Finds", for every learner alike: within the step budget (200) the learner commits to
a basket by its own documented stopping test (posterior 0.99 for the posterior
learners; see :class:`~neurocoach.learn.basket_learners.QLearningConfig` for
Q-learning), and the run counts as found when that basket is the chosen one. Steps are
counted to commitment (the budget for a run that never commits).

:func:`run` writes ``seed001.json`` (``replay``, ``simulation``, ``rng_seed``,
``config``, ``versions``, ``seed_reported``) and the Q-value figures (the seed's
Figs. 4-5) into a fresh directory. The simulation through the EEG layer is not built
yet; ``simulation`` says so and holds no numbers.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from neurocoach._validate import InputError, check_int, check_option
from neurocoach.experiments.decode_reported import SEED001_CONFUSION
from neurocoach.experiments.run_dir import versions, write_json_exclusive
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

logger = logging.getLogger(__name__)

__all__ = [
    "KIND",
    "LEARNERS",
    "PARTICIPANTS",
    "RESULTS_FILENAME",
    "SEED001_CHOSEN_BASKET",
    "SEED001_TRANSFER",
    "SEED_REPORTED",
    "SIZES",
    "Seed001Config",
    "calibration_confusion",
    "replay_decoder",
    "replay_participant",
    "run",
    "transfer_confusion",
    "transfer_derived",
    "wilson_interval",
]

KIND = "seed001"
RESULTS_FILENAME = "seed001.json"
SIZES = ("small", "paper")
PARTICIPANTS = ("P1", "P2")
#: Learners compared: Q-learning as the seed ran it, and the target posterior reading
#: all five classes or only Correct versus error.
LEARNERS = ("q_learning", "target_posterior", "target_posterior_correct_only")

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


def wilson_interval(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion ``successes / n``."""
    n = check_int("n", n, min_value=1)
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


@dataclass(frozen=True)
class Seed001Config:
    """Settings of the study.

    Attributes
    ----------
    runs : int
        Runs per participant and learner (small 1000, paper 10000).
    budget : int
        Steps allowed before a run counts as not found.
    q_learning : QLearningConfig
    posterior : PosteriorConfig
        Settings of ``target_posterior``; ``target_posterior_correct_only`` uses the
        same with ``evidence="correct"``.
    participants : tuple of str
    """

    runs: int = 1000
    budget: int = 200
    q_learning: QLearningConfig = field(default_factory=QLearningConfig)
    posterior: PosteriorConfig = field(default_factory=PosteriorConfig)
    participants: tuple[str, ...] = PARTICIPANTS

    def __post_init__(self) -> None:
        check_int("--runs", self.runs, min_value=1)
        check_int("budget", self.budget, min_value=1)
        for p in self.participants:
            _participant(p)
        if self.q_learning.budget != self.budget or self.posterior.budget != self.budget:
            raise InputError("the learners' budgets must equal the study's budget "
                             f"({self.budget}).")

    @classmethod
    def preset(cls, size: str, runs: int | None = None) -> "Seed001Config":
        """``small`` (1000 runs) or ``paper`` (10000 runs); ``runs`` overrides."""
        check_option("--size", size, SIZES)
        default = 1000 if size == "small" else 10000
        return cls(runs=default if runs is None else runs)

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
        return d


def _learner(name: str, config: Seed001Config, participant: str):
    if name == "q_learning":
        return lambda dec, n, rng: run_q_learning(dec, n, config.q_learning, rng)
    post = config.posterior
    if name == "target_posterior_correct_only":
        post = dataclasses.replace(post, evidence="correct")
    calib = calibration_confusion(participant)
    return lambda dec, n, rng: run_target_posterior(dec, n, calib, post, rng)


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
        "mean_steps_committed": mean,
        "mean_steps_committed_ci95": [mean - half, mean + half],
        "committed_basket_counts": np.bincount(outcome.committed_basket + 1,
                                               minlength=N_BASKETS + 1)[1:].tolist(),
        "uncommitted_runs": int((~committed).sum()),
        "runs": int(n),
        "budget": int(budget),
    }


def replay_participant(participant: str, config: Seed001Config, rng_seed: int,
                       ) -> tuple[dict, dict[str, LearnerOutcome]]:
    """Replay every learner on one participant's transfer table.

    Parameters
    ----------
    participant : {"P1", "P2"}
    config : Seed001Config
    rng_seed : int
        Root seed; learner ``j`` of participant ``i`` draws from
        ``SeedSequence(rng_seed, spawn_key=(1, i, j))``.

    Returns
    -------
    summary : dict
        ``chosen_basket`` (1-based), ``learners`` -> per-learner summary.
    outcomes : dict of LearnerOutcome
    """
    _participant(participant)
    decode = replay_decoder(transfer_confusion(participant))
    chosen0 = SEED001_CHOSEN_BASKET[participant] - 1
    i = PARTICIPANTS.index(participant)
    learners, outcomes = {}, {}
    for j, name in enumerate(LEARNERS):
        rng = np.random.default_rng(np.random.SeedSequence(rng_seed, spawn_key=(1, i, j)))
        outcome = _learner(name, config, participant)(decode, config.runs, rng)
        outcomes[name] = outcome
        learners[name] = _summary(outcome, chosen0, config.budget)
        logger.info("replay %s %s: found %.3f", participant, name,
                    learners[name]["success_share"])
    return {"chosen_basket": chosen0 + 1,
            "transfer_row_labels": list(TRANSFER_ROW_LABELS[participant]),
            "learners": learners}, outcomes


def _q_figure(path: Path, participant: str, outcome: LearnerOutcome, chosen0: int) -> dict:
    """Plot Q-values per action against steps for the first run that found the basket."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    found = np.flatnonzero(outcome.found(chosen0))
    run_index = int(found[0]) if found.size else 0
    q = outcome.trace[:, run_index, :]
    steps = int(outcome.steps[run_index])
    fig = Figure(figsize=(6.4, 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x = np.arange(1, steps + 1)
    for a in range(N_BASKETS):
        label = f"basket {a + 1}" + (" (chosen)" if a == chosen0 else "")
        ax.plot(x, q[:steps, a], lw=2.0 if a == chosen0 else 1.2, label=label)
    ax.set_xlabel("step")
    ax.set_ylabel("Q-value")
    ax.set_title(f"Q-learning on the replay of the seed's table, {participant} "
                 f"(run {run_index})")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=100)
    return {"file": path.name, "run": run_index, "steps": steps,
            "found": bool(outcome.found(chosen0)[run_index])}


def run(directory: Path, config: Seed001Config, rng_seed: int) -> dict:
    """Run the replay study, write ``seed001.json`` and the figures into ``directory``.

    ``directory`` must exist (see :func:`neurocoach.experiments.run_dir.new_run_dir`).
    The JSON is written last and whole, after the figures.
    """
    directory = Path(directory)
    rng_seed = check_int("--seed", rng_seed, min_value=0)
    participants, figures = {}, {}
    for p in config.participants:
        summary, outcomes = replay_participant(p, config, rng_seed)
        summary["calibration_confusion"] = calibration_confusion(p).tolist()
        summary["transfer_confusion"] = transfer_confusion(p).tolist()
        participants[p] = summary
        fig_num = 4 if p == "P1" else 5
        figures[p] = _q_figure(directory / f"fig{fig_num}_q_values_{p}.png", p,
                               outcomes["q_learning"], SEED001_CHOSEN_BASKET[p] - 1)
    results = {
        "replay": {"participants": participants, "figures": figures,
                   "classes": list(CLASS_NAMES),
                   "note": "decoded classes drawn from the seed's Tables III-IV; learners "
                           "use only Tables I-II"},
        "simulation": {"built": False, "participants": {},
                       "note": "simulated observers through the EEG layer: not yet built; "
                               "no numbers"},
        "rng_seed": rng_seed,
        "config": config.as_dict(),
        "versions": versions(),
        "seed_reported": SEED_REPORTED,
    }
    write_json_exclusive(directory / RESULTS_FILENAME, results)
    return results
