"""Seed 000's closed loop, end to end, on simulated people, EEG and physics.

Phases, each a function of the config and the run's random streams:

1. **panel** -- the experts (throwing style, skill) and their brains (EEG subjects).
2. **calibration** -- the offline phase: experts throw, EEG is recorded, the ERD/ERS
   and ErrP detectors are cross-validated (5-fold) and then fitted on all of it. The
   calibration throws also fix the feasible range of each of the 18 action dimensions,
   which the quantiser cuts into ``bins_per_dim`` equal intervals.
3. **teaching** -- the online phase: for each expert and each of the 36 states a
   session of throws; every throw is detected (ERD/ERS), judged (ErrP: penalty; none:
   reward; no ERD/ERS: unused) and the expert's automaton updated; each trial is
   committed to the run store when it happens. The experts' SAPMs are averaged.
4. **test** -- the robot plans the best visited action of each state and throws it
   ``robot_throws_per_state`` times through the same arm model with execution noise.
5. **coaching** -- simulated children imitate the robot's planned throw and a human
   expert's own throws, over sessions.

Randomness: one ``SeedSequence(rng_seed)`` per run; every stream is a child keyed by
``(phase, participant, state, ...)`` through ``spawn_key``, so a resumed run draws what an
uninterrupted one draws, whatever was already done.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach._random import keyed_generator
from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.bci.feedback import Feedback, FeedbackDecoder
from neurocoach.bci.source import SimulatedSession, TrialRecording, simulated_recordings
from neurocoach.eeg import detectors as det
from neurocoach.eeg.simulate import (
    DEFAULT_PARAMS,
    EEGSimulatorParams,
    draw_subject,
    simulate_trials,
)
from neurocoach.experiments.seed000.reported import SEED_REPORTED
from neurocoach.experiments.seed000.summary import summarise
from neurocoach.learn.automaton import PLANNING, RULES, LearningAutomaton
from neurocoach.learn.quantise import ActionQuantiser
from neurocoach.learn.throw_library import ThrowLibrary, ThrowParameters, plan_actions
from neurocoach.people.throwers import (
    ExpertThrower,
    Throw,
    Trainee,
    enact,
    make_expert_panel,
)
from neurocoach.report.seed000_figures import save_figures
from neurocoach.robot.imitation import ROBOT_ARM, joints_from_junctions, retarget
from neurocoach.store import run_dir as rd
from neurocoach.store import run_store
from neurocoach.store.run_store import RunStore, Trial
from neurocoach.world.ring_throw import (
    N_STATES,
    RingConfiguration,
    draw_configurations,
    simulate_throws,
)

logger = logging.getLogger(__name__)

SIZES = ("small", "paper")
TEACHING_MODES = ("expert", "automaton")
#: Why each teaching mode is what it is; written into ``results.json`` (``teaching``).
TEACHING_MODE_NOTES = {
    "expert": "the default: the experts throw as they would and the automaton learns from "
              "the measured, quantised throws. The seed's step 2 draws actions by the "
              "roulette wheel, but its experts throw freely while the EEG grades them "
              "(section II), and most of the 2^18 cells are throws nobody would make: "
              "drawn ones send the experts far from the ring (docs/seed000.md).",
    "automaton": "the seed's step 2: the automaton draws each teaching throw by its "
                 "roulette wheel and the expert enacts the drawn cell.",
}
KIND = "seed000"

_PANEL, _CALIBRATION, _TEACHING, _TEST, _COACHING = range(5)
ROBOT_TEST_PHASE: int = _TEST
COACHING_PHASE: int = _COACHING
"""Stream keys of the robot test's boxes and of the coaching sessions, for studies that
must use the same boxes and children (:mod:`neurocoach.experiments.seed000.robot_evaluate`)."""


@dataclass(frozen=True)
class Seed000Config:
    """Every parameter of a seed-000 run.

    Parameters
    ----------
    size : {"small", "paper"}
        The preset the other defaults come from (see :data:`PRESETS`).
    n_experts : int
        Expert throwers (seed 000: 10).
    throws_per_session : int
        Throws in each expert's session at one state (seed 000: 50).
    n_calibration_trials : int
        Offline calibration throws, pooled over experts (seed 000: 18,000).
    robot_throws_per_state : int
        Test-phase throws by the robot per state (seed 000: 50).
    n_trainees : int
        Simulated children (seed 000: 20).
    coaching_throws_per_session : int
        Throws per child, coaching condition and session (seed 000: 50); one session
        per state, in an order drawn per child.
    bins_per_dim : int
        Quantisation intervals per action dimension (seed 000: 2, 2**18 actions).
    rule : str
        Automaton update rule (:data:`neurocoach.learn.automaton.RULES`).
    planning : {"probability", "reward"}
        Plan by the highest probability (II.D) or the highest cumulative reward (IV.B).
    detectors : {"ours", "paper"}
        The detector pair the online loop uses
        (:func:`neurocoach.eeg.detectors.make_detector_pair`). Both pairs are always
        cross-validated and reported; on plausible simulated people the seed's pairs
        are near chance (see the README), so ours is the default.
    teaching_mode : {"expert", "automaton"}
        Who chooses each teaching throw (see :func:`teach`).
    blink_uv : float
        The simulated experts' blinks at the frontal pole, µV
        (:attr:`~neurocoach.eeg.simulate.EEGSimulatorParams.blink_uv`); 0 (default):
        no blinks.
    ocular_ica : bool
        Seed 000's eye-blink ICA in both detector pairs
        (:func:`neurocoach.eeg.detectors.blink_ica`); off by default (see
        docs/seed000.md: on seven electrodes it removes more brain signal than blink).
    alpha, reward, penalty : float
        Automaton constants (seed 000: 0.05, +0.01, -0.01).
    """

    size: str = "small"
    n_experts: int = 4
    throws_per_session: int = 20
    n_calibration_trials: int = 400
    robot_throws_per_state: int = 50
    n_trainees: int = 4
    coaching_throws_per_session: int = 10
    bins_per_dim: int = 2
    rule: str = "normalised"
    planning: str = "probability"
    detectors: str = "ours"
    teaching_mode: str = "expert"
    blink_uv: float = 0.0
    ocular_ica: bool = False
    alpha: float = 0.05
    reward: float = 0.01
    penalty: float = -0.01

    def __post_init__(self) -> None:
        check_option("size", self.size, SIZES)
        check_int("n_experts", self.n_experts, min_value=1, max_value=1000)
        check_int("throws_per_session", self.throws_per_session, min_value=1)
        check_int("n_calibration_trials", self.n_calibration_trials, min_value=20)
        check_int("robot_throws_per_state", self.robot_throws_per_state, min_value=1)
        check_int("n_trainees", self.n_trainees, min_value=0)
        check_int("coaching_throws_per_session", self.coaching_throws_per_session, min_value=1)
        check_int("bins_per_dim", self.bins_per_dim, min_value=1, max_value=3)
        check_option("rule", self.rule, RULES)
        check_option("planning", self.planning, PLANNING)
        check_option("detectors", self.detectors, det.DETECTOR_PAIRS)
        check_option("teaching_mode", self.teaching_mode, TEACHING_MODES)
        check_float("blink_uv", self.blink_uv, min_value=0.0, max_value=1000.0)
        if not isinstance(self.ocular_ica, bool):
            raise InputError(f"ocular_ica must be true or false; got {self.ocular_ica!r}.")

    @classmethod
    def preset(cls, size: str, **overrides: Any) -> Seed000Config:
        """Return the ``small`` or ``paper`` preset, with ``overrides`` applied."""
        check_option("size", size, SIZES)
        return cls(**{**PRESETS[size], "size": size, **overrides})

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


PRESETS: dict[str, dict[str, Any]] = {
    # minutes on 2 cores: 4 experts x 36 states x 20 throws = 2,880 online trials
    "small": dict(n_experts=4, throws_per_session=20, n_calibration_trials=400,
                  robot_throws_per_state=50, n_trainees=4, coaching_throws_per_session=10),
    # seed 000's own scale: 10 x 36 x 50 = 18,000 online trials, 20 children x 36 x 50
    "paper": dict(n_experts=10, throws_per_session=50, n_calibration_trials=18000,
                  robot_throws_per_state=50, n_trainees=20, coaching_throws_per_session=50),
}


# ------------------------------------------------------------------------ people
@dataclass(frozen=True)
class Panel:
    """The simulated experts: how each throws and what each one's brain emits."""

    experts: list[ExpertThrower]
    brains: list[EEGSimulatorParams]


def make_panel(config: Seed000Config, rng_seed: int) -> Panel:
    experts = make_expert_panel(config.n_experts, keyed_generator(rng_seed, _PANEL, 0))
    person = dataclasses.replace(DEFAULT_PARAMS, blink_uv=float(config.blink_uv))
    brains = [draw_subject(keyed_generator(rng_seed, _PANEL, 1, e), person)
              for e in range(config.n_experts)]
    return Panel(experts, brains)


def session_configuration(rng: np.random.Generator, state: int, n: int) -> RingConfiguration:
    """One session's box: pan and tilt drawn within the state's bins, fixed for n throws."""
    one = draw_configurations(np.array([state]), rng)
    return one.subset(np.zeros(n, dtype=int))


# ------------------------------------------------------------------- calibration
@dataclass
class Calibration:
    decoder: FeedbackDecoder
    quantiser: ActionQuantiser
    metrics: dict[str, dict[str, float]]


def calibrate(config: Seed000Config, panel: Panel, rng_seed: int) -> Calibration:
    """The offline phase: detectors cross-validated then fitted, action ranges fixed."""
    n_per_expert = np.full(config.n_experts, config.n_calibration_trials // config.n_experts)
    n_per_expert[: config.n_calibration_trials % config.n_experts] += 1
    trials, failures, actions = [], [], []
    for e, (expert, brain) in enumerate(zip(panel.experts, panel.brains)):
        rng = keyed_generator(rng_seed, _CALIBRATION, e)
        states = rng.integers(N_STATES, size=int(n_per_expert[e]))
        box = draw_configurations(states, rng)
        throw = expert.throw(box, rng)
        outcome = simulate_throws(throw.release_position_m, throw.release_velocity_mps, box)
        trials.append(simulate_trials(np.ones(len(states), bool), ~outcome.success, rng, brain))
        failures.append(~outcome.success)
        actions.append(throw.action_vector)
    trials_v = np.concatenate(trials)
    failed = np.concatenate(failures)
    X_erd, y_erd = det.erd_epochs(trials_v, DEFAULT_PARAMS)
    X_errp, y_errp = det.errp_epochs(trials_v, failed, DEFAULT_PARAMS)
    metrics: dict[str, Any] = {}
    for p, pair in enumerate(det.DETECTOR_PAIRS):
        erd_pipe, errp_pipe = det.make_detector_pair(pair, ocular_ica=config.ocular_ica)
        for name, pipe, X, y in (("erd", erd_pipe, X_erd, y_erd),
                                 ("errp", errp_pipe, X_errp, y_errp)):
            scores = det.cross_validate_detector(
                pipe, X, y, 5,
                rng=keyed_generator(rng_seed, _CALIBRATION, 1000 + 2 * p + (name == "errp")))
            metrics.setdefault(pair, {})[name] = {
                k: v for k, v in scores.items() if k != "y_pred"}
    erd, errp = det.make_detector_pair(config.detectors, ocular_ica=config.ocular_ica)
    erd.fit(X_erd, y_erd)
    errp.fit(X_errp, y_errp)
    decoder = FeedbackDecoder(erd, errp)
    quantiser = ActionQuantiser.from_samples(np.concatenate(actions), config.bins_per_dim)
    metrics["calibration"] = {
        "n_trials": int(len(trials_v)),
        "failure_rate": float(failed.mean()),
    }
    return Calibration(decoder, quantiser, metrics)


# ----------------------------------------------------------------------- teaching
def _new_automaton(config: Seed000Config, n_actions: int) -> LearningAutomaton:
    return LearningAutomaton(N_STATES, n_actions, rule=config.rule, alpha=config.alpha,
                             reward=config.reward, penalty=config.penalty)


def learn_from_trial(automaton: LearningAutomaton, library: ThrowLibrary, state: int,
                     action: int, reward: float | None, params: dict[str, Any]) -> None:
    """What one teaching trial does to the learner: the SAPM's update, the throw library.

    ``params`` holds the measured throw (``q``, ``qdot``, ``release_position_m``,
    ``release_velocity_mps``) and the box's ``pan_rad``; a trial without a reward (not
    used) changes nothing. The closed loop, its resume and the live loop all call this.
    """
    if reward is None:
        return
    automaton.update(state, action, reward > 0)
    throw = {k: np.asarray(v) for k, v in params.items() if k != "pan_rad"}
    library.add(state, action, ThrowParameters(**throw).rotated(-params["pan_rad"]),
                rewarded=reward > 0)


def _apply(automaton: LearningAutomaton, library: ThrowLibrary, trial: Trial) -> None:
    """What one stored teaching trial does to the learner (also when replaying the log)."""
    learn_from_trial(automaton, library, trial.state, trial.action, trial.reward, trial.params)


def teach(
    config: Seed000Config, panel: Panel, calibration: Calibration, store: RunStore,
    run_id: int, rng_seed: int, advance: Callable[[int], None],
) -> tuple[LearningAutomaton, list[LearningAutomaton], ThrowLibrary]:
    """The online phase; returns the averaged SAPM, the experts' SAPMs and the library.

    ``config.teaching_mode`` picks who chooses the throw: ``"expert"`` (the default:
    the expert throws as they would, the automaton learns from the measured, quantised
    action) or ``"automaton"`` (exploration: the automaton draws an action by its
    roulette wheel and the expert enacts it, see :func:`enact_action`).
    """
    n_actions = calibration.quantiser.n_actions
    n = config.throws_per_session
    library = ThrowLibrary()
    automata = []
    for e, (expert, brain) in enumerate(zip(panel.experts, panel.brains)):
        automaton = _new_automaton(config, n_actions)
        for state in range(N_STATES):
            rng = keyed_generator(rng_seed, _TEACHING, e, state)
            box = session_configuration(rng, state, n)
            session_id, completed = store.session(
                run_id, "teaching", f"expert-{e}", state,
                {"distance_m": float(box.distance_m[0]), "tilt_rad": float(box.tilt_rad[0]),
                 "pan_rad": float(box.pan_rad[0])},
            )
            done = store.trials(session_id)
            for trial in done:  # the log is the source of truth: replay it
                _apply(automaton, library, trial)
            advance(len(done))
            if len(done) < n and config.teaching_mode == "expert":
                recordings = list(SimulatedSession(expert, brain, box, rng).recordings())
                recordings = recordings[len(done):]
                actions = calibration.quantiser.index(
                    np.stack([r.action_vector for r in recordings]))
                for t, rec, action, feedback in zip(
                    range(len(done), n), recordings, actions,
                    calibration.decoder.decode(recordings),
                ):
                    _record(store, automaton, library, session_id, t, state, int(action),
                            rec, feedback, float(box.pan_rad[t]))
                    advance(1)
            for t in range(len(done), n) if config.teaching_mode == "automaton" else ():
                trial_rng = keyed_generator(rng_seed, _TEACHING, e, state, 1 + t)
                action = automaton.select(state, trial_rng)
                one_box = box.subset(np.array([t]))
                throw = enact_action(expert, state, action, one_box, library,
                                     calibration.quantiser, trial_rng)
                rec = simulated_recordings(throw, one_box, brain, trial_rng)[0]
                _record(store, automaton, library, session_id, t, state, action, rec,
                        calibration.decoder.decode([rec])[0], float(box.pan_rad[t]))
                advance(1)
            if not completed:
                store.complete_session(session_id)
        automata.append(automaton)
    return LearningAutomaton.mean(automata), automata, library


def _record(store: RunStore, automaton: LearningAutomaton, library: ThrowLibrary,
            session_id: int, t: int, state: int, action: int, rec: TrialRecording,
            feedback: Feedback, pan_rad: float) -> None:
    """Commit one teaching trial to the store, then let the learner see it."""
    trial = Trial(
        session_id, t, state, action, bool(rec.success), rec.miss_radial_m,
        feedback.erd_detected, feedback.errp_probability, feedback.errp_detected,
        feedback.reward,
        {"q": rec.throw.q.tolist(), "qdot": rec.throw.qdot.tolist(),
         "release_position_m": rec.throw.release_position_m.tolist(),
         "release_velocity_mps": rec.throw.release_velocity_mps.tolist(),
         "pan_rad": pan_rad},
    )
    store.add_trial(trial)
    _apply(automaton, library, trial)


def enact_action(expert: ExpertThrower, state: int, action: int, box: RingConfiguration,
                 library: ThrowLibrary, quantiser: ActionQuantiser,
                 rng: np.random.Generator) -> Throw:
    """A person enacts an action index chosen for them (exploration), with motor noise.

    A cell somebody already threw is enacted as its mean throw (turned to the box's
    pan, retargeted onto the person's arm); a never-visited cell as the joint motion
    closest to the centre of its 18-dimensional cell
    (:func:`~neurocoach.robot.imitation.joints_from_junctions`), starting from the
    person's own aimed throw. Most of the 2**18 cell centres are not throws anyone
    would make, which is what exploration over this action space costs.
    """
    arm = expert.arm
    if (state, action) in library:
        mean = library.throw_for(state, action).rotated(float(box.pan_rad[0]))
        q, qdot = retarget(arm, mean.q[None], mean.release_position_m[None],
                           mean.release_velocity_mps[None])
    else:
        lo, hi = np.radians(expert.elevation_range_deg)
        aimed = expert.intended_throw(box, np.array([(lo + hi) / 2]))
        q, qdot = joints_from_junctions(arm, quantiser.centres(np.array([action])), aimed.q)
    return enact(q, qdot, arm, expert.joint_noise_rad, expert.velocity_noise_fraction, rng)


# ---------------------------------------------------------------------- the robot


def robot_demonstration(mean: ThrowParameters, box: RingConfiguration,
                        rng: np.random.Generator) -> Throw:
    """The robot throws a cell's mean (box-frame) throw at each box, on its own arm.

    The waist turns the throw to the box's pan, then the release is retargeted onto
    the robot's arm (:func:`~neurocoach.robot.imitation.retarget`) and performed with
    the robot's execution noise.
    """
    n = len(box)
    turned = mean.rotated(float(box.pan_rad[0]))
    q, qdot = retarget(ROBOT_ARM, np.tile(turned.q, (n, 1)),
                       np.tile(turned.release_position_m, (n, 1)),
                       np.tile(turned.release_velocity_mps, (n, 1)))
    return enact(q, qdot, ROBOT_ARM, rng=rng)


def robot_test(
    config: Seed000Config, sapm: LearningAutomaton, library: ThrowLibrary,
    store: RunStore, run_id: int, rng_seed: int, advance: Callable[[int], None],
) -> np.ndarray:
    """The test phase: the robot throws its planned action; returns the plan (36,)."""
    plan = plan_actions(sapm, by=config.planning)
    n = config.robot_throws_per_state
    for state in range(N_STATES):
        rng = keyed_generator(rng_seed, _TEST, state)
        box = session_configuration(rng, state, n)
        session_id, completed = store.session(
            run_id, "test", "robot", state, {"action": int(plan[state])}
        )
        if completed:
            advance(n)
            continue
        if plan[state] < 0:  # nobody ever threw here: no plan, every throw fails
            outcomes = [(False, None)] * n
            params = [{}] * n
        else:
            throw = robot_demonstration(library.throw_for(state, int(plan[state])), box, rng)
            result = simulate_throws(throw.release_position_m, throw.release_velocity_mps, box)
            outcomes = list(zip(result.success.tolist(), result.miss_radial_m.tolist()))
            params = [{}] * n
        have = len(store.trials(session_id))
        for t in range(have, n):
            success, miss = outcomes[t]
            store.add_trial(Trial(session_id, t, state, int(plan[state]), success, miss,
                                  None, None, None, None, params[t]))
        store.complete_session(session_id)
        advance(n)
    return plan


def coach(
    config: Seed000Config, panel: Panel, plan: np.ndarray, library: ThrowLibrary,
    store: RunStore, run_id: int, rng_seed: int, advance: Callable[[int], None],
    *, robot_shows: Callable | None = None,
) -> None:
    """Children imitate the robot's planned throw and a human expert's own throws.

    ``robot_shows(state, box, rng) -> (q, qdot)`` or None gives the robot's shown
    throws as joint motion on the robot-coached child's arm (shapes (n, 5)), or None
    when the robot shows nothing; default: the closed loop's human-arm robot repeating
    the planned cell (:func:`robot_demonstration`). The human-coached sessions do not
    depend on it.
    """
    if robot_shows is None:
        def robot_shows(state: int, box: RingConfiguration, rng: np.random.Generator):
            if plan[state] < 0:
                return None
            demo = robot_demonstration(library.throw_for(state, int(plan[state])), box, rng)
            return demo.q, demo.qdot

    n = config.coaching_throws_per_session
    for child in range(config.n_trainees):
        order = keyed_generator(rng_seed, _COACHING, child, 0).permutation(N_STATES)
        trainer = panel.experts[child % config.n_experts]
        for session_index, state in enumerate(order):
            for condition, code in (("robot", 1), ("human", 2)):
                rng = keyed_generator(rng_seed, _COACHING, child, code, int(state))
                box = session_configuration(rng, int(state), n)
                session_id, completed = store.session(
                    run_id, f"coaching-{condition}", f"child-{child}", int(state),
                    {"session_index": session_index},
                )
                if completed:
                    advance(n)
                    continue
                if condition == "robot":
                    shown = robot_shows(int(state), box, rng)
                    demonstrator_arm = ROBOT_ARM
                else:
                    demo = trainer.throw(box, rng)
                    shown = demo.q, demo.qdot
                    demonstrator_arm = trainer.arm
                if shown is None:
                    results = [(False, None)] * n
                else:
                    # a child scales the shown movement to its own body, which we do not
                    # model: it imitates the joint motion on an arm of the demonstrator's size
                    trainee = Trainee(arm=demonstrator_arm)
                    imitation = trainee.imitate(*shown, session_index, rng)
                    out = simulate_throws(imitation.release_position_m,
                                          imitation.release_velocity_mps, box)
                    results = list(zip(out.success.tolist(), out.miss_radial_m.tolist()))
                have = len(store.trials(session_id))
                for t in range(have, n):
                    success, miss = results[t]
                    store.add_trial(Trial(session_id, t, int(state), None, success, miss,
                                          None, None, None, None, {}))
                store.complete_session(session_id)
                advance(n)


def total_trials(config: Seed000Config) -> int:
    """Trials a whole run stores (for progress bars)."""
    return N_STATES * (
        config.n_experts * config.throws_per_session
        + config.robot_throws_per_state
        + 2 * config.n_trainees * config.coaching_throws_per_session
    )


# --------------------------------------------------------------------- the run
def run(
    run_dir: Path,
    config: Seed000Config | None = None,
    rng_seed: int = 0,
    *,
    resume: bool = False,
    advance: Callable[[int], None] | None = None,
    on_total: Callable[[int], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) the whole seed-000 loop in ``run_dir``; return ``results.json``.

    Parameters
    ----------
    run_dir : Path
        A directory made by :func:`~neurocoach.store.run_dir.new_run_dir`, or with
        ``resume=True`` a run directory whose run was stopped before its end.
    config : Seed000Config, optional
        Ignored when resuming (the stored config is used). Default: the small preset.
    rng_seed : int
        The run's seed (ignored when resuming: the stored one is used).
    resume : bool
        Continue the run stored in ``run_dir``.
    advance, on_total : callable, optional
        Progress hooks: ``on_total(n)`` once with the number of trials, ``advance(k)``
        as trials are done (replayed ones included).
    """
    run_dir = Path(run_dir)
    advance = advance or (lambda k: None)
    run_dir, store, config, rng_seed, run_id = run_store.begin_run(
        run_dir, KIND, Seed000Config, rd.RESULTS_FILENAME, resume=resume,
        config=config or Seed000Config.preset("small"), rng_seed=rng_seed)
    if on_total:
        on_total(total_trials(config))
    with store:
        logger.info("seed000 run %s: calibration", run_dir)
        panel = make_panel(config, rng_seed)
        calibration = calibrate(config, panel, rng_seed)
        logger.info("seed000 run %s: teaching", run_dir)
        sapm, automata, library = teach(config, panel, calibration, store, run_id,
                                        rng_seed, advance)
        plan = robot_test(config, sapm, library, store, run_id, rng_seed, advance)
        coach(config, panel, plan, library, store, run_id, rng_seed, advance)
        used = calibration.metrics[config.detectors]
        metrics = {"erd": {**used["erd"], "pair": config.detectors},
                   "errp": {**used["errp"], "pair": config.detectors},
                   "pairs": {k: calibration.metrics[k] for k in det.DETECTOR_PAIRS}}
        results = summarise(store, run_id, metrics, plan, len(library),
                            calibration.quantiser.n_actions)
        results["calibration"] = calibration.metrics["calibration"]
        results["teaching"]["mode"] = config.teaching_mode
        results["teaching"]["mode_note"] = TEACHING_MODE_NOTES[config.teaching_mode]
        results["teaching"]["expert_success_rate_by_expert"] = [
            float(np.mean([t.success for p, t in store.iter_trials(run_id, "teaching")
                           if p == f"expert-{e}"]))
            for e in range(config.n_experts)
        ]
        results.update({
            "experiment": KIND,
            "rng_seed": rng_seed,
            "config": config.to_dict(),
            "versions": rd.versions(),
            "seed_reported": SEED_REPORTED,
        })
        results["figures"] = save_figures(results, sapm, automata, run_dir)
        rd.write_json_exclusive(run_dir / rd.RESULTS_FILENAME, results)
        store.set_status(run_id, "complete")
    return results
