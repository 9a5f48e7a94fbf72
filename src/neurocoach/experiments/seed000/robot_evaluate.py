"""Seed 000's robot test (Table V, Fig. 7) on the Jaco arm in MuJoCo.

What runs
---------
1. **The SAPM**, built exactly as the closed loop builds it for its robot test
   (:mod:`neurocoach.experiments.seed000.study`): the same panel, calibration and teaching
   phases with the same random streams, so that with the same ``--seed`` and teaching
   settings the plan and the throw library are the closed loop's. Every teaching trial
   is committed to the run store (``run.sqlite``) as it happens.
2. **The plan**: the best visited action of each state (seed 000, II.D / IV.B), enacted
   as the throw library's mean throw of that cell (box frame), turned to the session's
   pan by the waist joint and mapped onto the Jaco
   (:func:`neurocoach.robot.jaco.throw_to_joints`: IK for the release point, ``J^+ v``
   for the release velocity). A planned release the arm cannot reach is *not* thrown
   elsewhere: the state's throws count as failures and the row says why.
3. **The test**: each state's box is the closed loop's test-session box (same stream);
   the Jaco throws ``throws_per_state`` times with execution noise on its joint angles
   and velocities (the closed loop's robot noise SDs, :data:`ROBOT_EXECUTION_NOISE_RAD`
   and :data:`ROBOT_EXECUTION_NOISE_FRACTION`, applied to the Jaco's six joints), and
   MuJoCo decides each outcome (:class:`neurocoach.robot.jaco_scene.JacoThrowScene`).
   Each throw is committed to the store.
4. **Coaching** (Table VI): the closed loop's children imitate the Jaco's MuJoCo
   throws (through the release they see) or a human trainer's throws
   (:mod:`neurocoach.experiments.seed000.robot_coaching`), in ``coaching`` of ``robot.json``.
5. **Agreement figures**: DH forward kinematics against MuJoCo's grip-point site over
   ``n_fk_configs`` random postures within limits; MuJoCo's flight against the
   ring-throw world's ballistic solver on the same release states (the throws whose
   ball touched nothing before descending through the ring height).
6. **Figures** (``figures`` of ``robot.json``), each with seed 000's values beside ours:
   ``robot_by_state.png`` (Table V), ``robot_precision_by_distance.png`` (Fig. 7) and
   ``coaching_by_distance.png`` (Table VI), the closed loop's figures drawn for the Jaco.

Sizes: ``small`` teaches with the closed loop's small preset (4 experts, 20 throws per
session) and throws 20 times in each of the 36 states (about a minute on this 2-core
machine: 57 s measured under load, about 26 s of it teaching);
``paper`` teaches at the seed's scale (10 experts, 50 throws per session, 18,000
calibration trials) and throws 50 times per state, as the seed. Its calibration alone
ran for more than 8 minutes here without finishing (we stopped it); the seed's
teaching scale with 400 calibration trials (``preset("paper", n_calibration_trials=400)``)
took under 5 minutes.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach._random import keyed_generator
from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.experiments.seed000 import study as s0
from neurocoach.experiments.seed000.reported import SEED_REPORTED
from neurocoach.experiments.seed000.robot_coaching import coach_with_jaco
from neurocoach.experiments.seed000.study import Seed000Config
from neurocoach.experiments.seed000.summary import coaching_summary, fig7_summary
from neurocoach.learn.automaton import PLANNING
from neurocoach.learn.throw_library import plan_actions
from neurocoach.people.throwers import (
    ROBOT_EXECUTION_NOISE_FRACTION,
    ROBOT_EXECUTION_NOISE_RAD,
)
from neurocoach.report.seed000_figures import robot_figures
from neurocoach.robot import jaco_scene as js
from neurocoach.robot.jaco import JOINT_LIMITS_RAD, throw_to_joints
from neurocoach.store import run_dir as rd
from neurocoach.store import run_store
from neurocoach.store.run_store import Trial
from neurocoach.world.ring_throw import N_STATES, simulate_throws, state_description

logger = logging.getLogger(__name__)

SIZES = ("small", "paper")
KIND = "robot"
RESULTS_FILENAME = "robot.json"
THRESHOLDS_IN = (6, 8, 10)
INCH_M = 0.0254
_FK_STREAM, _NOISE_STREAM = 101, 102


@dataclass(frozen=True)
class RobotEvaluateConfig:
    """Every parameter of a robot evaluation.

    Parameters
    ----------
    size : {"small", "paper"}
        The preset (see :data:`PRESETS`).
    n_experts, throws_per_session, n_calibration_trials, bins_per_dim : int
        The closed loop's teaching settings
        (:class:`~neurocoach.experiments.seed000.study.Seed000Config`).
    rule, planning, detectors : str
        The closed loop's automaton rule, planning and detector pair.
    states : tuple of int
        States the robot is tested in (default all 36).
    throws_per_state : int
        Jaco throws per state (seed 000: 50).
    n_fk_configs : int
        Random postures for the FK agreement figure.
    execution_noise_rad, execution_noise_fraction : float
        SD of the Gaussian noise on each joint angle (rad) and the multiplicative noise
        on each joint velocity (fraction).
    windup_s : float
        Seconds of swing simulated with the ball in the hand before release.
    n_trainees, coaching_throws_per_session : int
        Children coached (each by the Jaco and by a human trainer, in every state) and
        throws per coaching session (the closed loop's settings).
    """

    size: str = "small"
    n_experts: int = 4
    throws_per_session: int = 20
    n_calibration_trials: int = 400
    bins_per_dim: int = 2
    rule: str = "normalised"
    planning: str = "probability"
    detectors: str = "ours"
    states: tuple[int, ...] = tuple(range(N_STATES))
    throws_per_state: int = 20
    n_fk_configs: int = 1000
    execution_noise_rad: float = ROBOT_EXECUTION_NOISE_RAD
    execution_noise_fraction: float = ROBOT_EXECUTION_NOISE_FRACTION
    windup_s: float = 0.02
    n_trainees: int = 4
    coaching_throws_per_session: int = 10

    def __post_init__(self) -> None:
        check_option("size", self.size, SIZES)
        check_option("planning", self.planning, PLANNING)
        check_int("throws_per_state", self.throws_per_state, min_value=1, max_value=10000)
        check_int("n_fk_configs", self.n_fk_configs, min_value=1, max_value=10**6)
        check_float("execution_noise_rad", self.execution_noise_rad, min_value=0.0,
                    max_value=0.5)
        check_float("execution_noise_fraction", self.execution_noise_fraction,
                    min_value=0.0, max_value=0.5)
        check_float("windup_s", self.windup_s, min_value=0.0, max_value=1.0)
        states = tuple(int(check_int("states", s, min_value=0, max_value=N_STATES - 1))
                       for s in self.states)
        if not states or len(set(states)) != len(states):
            raise InputError(f"states must be distinct state indices in [0, 35]; got {states}.")
        object.__setattr__(self, "states", states)
        self.teaching_config()  # the closed loop's checks on its own settings

    @classmethod
    def preset(cls, size: str, **overrides: Any) -> RobotEvaluateConfig:
        """Return the ``small`` or ``paper`` preset, with ``overrides`` applied."""
        check_option("size", size, SIZES)
        return cls(**{**PRESETS[size], "size": size, **overrides})

    def teaching_config(self):
        """The closed loop's config that builds this run's SAPM."""
        return Seed000Config.preset(
            self.size, n_experts=self.n_experts, throws_per_session=self.throws_per_session,
            n_calibration_trials=self.n_calibration_trials, bins_per_dim=self.bins_per_dim,
            rule=self.rule, planning=self.planning, detectors=self.detectors,
            robot_throws_per_state=self.throws_per_state, n_trainees=self.n_trainees,
            coaching_throws_per_session=self.coaching_throws_per_session)

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["states"] = list(self.states)
        return out


PRESETS: dict[str, dict[str, Any]] = {
    "small": dict(n_experts=4, throws_per_session=20, n_calibration_trials=400,
                  throws_per_state=20, n_fk_configs=1000, n_trainees=4,
                  coaching_throws_per_session=10),
    "paper": dict(n_experts=10, throws_per_session=50, n_calibration_trials=18000,
                  throws_per_state=50, n_fk_configs=10000, n_trainees=20,
                  coaching_throws_per_session=50),
}


def fk_agreement(scene, n_configs: int, rng: np.random.Generator) -> dict[str, Any]:
    """DH forward kinematics against MuJoCo's grip-point site over random postures.

    Postures are uniform within :data:`~neurocoach.robot.jaco.JOINT_LIMITS_RAD`, the
    stop-less joints within one turn ([-pi, pi]).
    """
    lim = JOINT_LIMITS_RAD.copy()
    lim[[0, 3, 4, 5]] = [-np.pi, np.pi]
    q = rng.uniform(lim[:, 0], lim[:, 1], size=(n_configs, 6))
    pos_err, rot_err = np.empty(n_configs), np.empty(n_configs)
    for i in range(n_configs):
        T_mj = scene.end_effector_pose(q[i])
        T_dh = scene.robot.forward(q[i])
        pos_err[i] = np.linalg.norm(T_mj[:3, 3] - T_dh[:3, 3])
        cos = np.clip((np.trace(T_mj[:3, :3].T @ T_dh[:3, :3]) - 1) / 2, -1, 1)
        rot_err[i] = np.arccos(cos)
    return {"n_configs": int(n_configs), "max_error_m": float(pos_err.max()),
            "mean_error_m": float(pos_err.mean()),
            "max_orientation_error_rad": float(rot_err.max()),
            "end_effector": "DH frame 6 vs dm_control's hand site 'gripsite'"}


def _within(miss: np.ndarray, inches: float) -> float:
    return float(np.mean(miss <= inches * INCH_M)) if miss.size else float("nan")


def _noisy(q: np.ndarray, qdot: np.ndarray, n: int, config: RobotEvaluateConfig,
           rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    qn = q[None, :] + config.execution_noise_rad * rng.standard_normal((n, 6))
    qdn = qdot[None, :] * (1.0 + config.execution_noise_fraction * rng.standard_normal((n, 6)))
    # a joint driven past its mechanical stop stays at the stop
    return np.clip(qn, JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1]), qdn


def run(
    run_dir: Path,
    config: RobotEvaluateConfig | None = None,
    rng_seed: int = 0,
    *,
    advance: Callable[[int], None] | None = None,
    on_total: Callable[[int], None] | None = None,
    resume: bool = False,
) -> dict[str, Any]:
    """Teach the SAPM, throw its plan on the MuJoCo Jaco, write and return ``robot.json``.

    Parameters
    ----------
    run_dir : Path
        A new or empty directory (:func:`~neurocoach.store.run_dir.new_run_dir`
        is applied: one that holds anything is refused), or with ``resume=True`` the
        directory of a stopped evaluation.
    config : RobotEvaluateConfig, optional
        Default: the small preset. Ignored when resuming (the stored one is used).
    rng_seed : int
        The run's seed; the teaching phases and the test boxes use the closed loop's
        streams of this seed. Ignored when resuming.
    advance, on_total : callable, optional
        Progress hooks counted in trials (teaching trials plus robot throws).
    resume : bool
        Continue the stopped evaluation in ``run_dir``: every committed trial is kept,
        and the states already thrown are thrown again in MuJoCo (their streams are keyed
        by state, so they give the same throws) to rebuild their rows without being
        stored twice; ``robot.json`` equals an uninterrupted run's but for the timings
        in ``throughput``.
    """
    advance = advance or (lambda k: None)
    run_dir, store, config, rng_seed, run_id = run_store.begin_run(
        run_dir, KIND, RobotEvaluateConfig, RESULTS_FILENAME, resume=resume,
        config=config or RobotEvaluateConfig.preset("small"), rng_seed=rng_seed)
    teach_cfg = config.teaching_config()
    if on_total:
        on_total(N_STATES * teach_cfg.n_experts * teach_cfg.throws_per_session
                 + len(config.states) * config.throws_per_state
                 + 2 * N_STATES * teach_cfg.n_trainees * teach_cfg.coaching_throws_per_session)
    with store:
        logger.info("robot evaluate %s: teaching the SAPM (closed loop)", run_dir)
        panel = s0.make_panel(teach_cfg, rng_seed)
        calibration = s0.calibrate(teach_cfg, panel, rng_seed)
        sapm, _, library = s0.teach(teach_cfg, panel, calibration, store, run_id,
                                    rng_seed, advance)
        plan = plan_actions(sapm, by=config.planning)
        expert_success = {s: [] for s in range(N_STATES)}
        for _, trial in store.iter_trials(run_id, "teaching"):
            expert_success[trial.state].append(trial.success)

        scene = js.JacoThrowScene()
        fk = fk_agreement(scene, config.n_fk_configs, keyed_generator(rng_seed, _FK_STREAM))
        logger.info("robot evaluate: FK max error %.4f m over %d postures",
                    fk["max_error_m"], fk["n_configs"])

        rows, all_success, all_miss, landing_diff = [], [], [], []
        ballistic_agree, n_unreachable, max_joint_speed = [], 0, 0.0
        throw_seconds, throw_cpu_seconds, n_thrown = 0.0, 0.0, 0
        n = config.throws_per_state
        for state in config.states:
            box_rng = keyed_generator(rng_seed, s0.ROBOT_TEST_PHASE, state)
            box = s0.session_configuration(box_rng, state, n)
            d = state_description(state)
            row: dict[str, Any] = {
                "state": state, "distance_ft": d["distance_ft"],
                "tilt_deg": list(d["tilt_deg"]), "pan_deg": list(d["pan_deg"]),
                "action": int(plan[state]),
                "box": {"distance_m": float(box.distance_m[0]),
                        "tilt_rad": float(box.tilt_rad[0]), "pan_rad": float(box.pan_rad[0])},
                "n_throws": n, "unreachable": None,
            }
            session_id, _ = store.session(run_id, "test", "jaco", state,
                                          {"action": int(plan[state]), **row["box"]})
            n_stored = len(store.trials(session_id))  # a resumed run keeps what it has
            success = np.zeros(n, dtype=bool)
            miss = np.full(n, np.inf)
            thrown = False
            if plan[state] >= 0:
                mean = library.throw_for(state, int(plan[state]))
                try:
                    jt = throw_to_joints(mean, float(box.pan_rad[0]))
                except InputError as err:
                    n_unreachable += 1
                    row["unreachable"] = str(err)
                    logger.warning("state %d: planned release unreachable: %s", state, err)
                else:
                    thrown = True
                    rng = keyed_generator(rng_seed, _NOISE_STREAM, state)
                    q, qdot = _noisy(jt.q, jt.qdot, n, config, rng)
                    start, start_cpu = time.perf_counter(), time.process_time()
                    out = scene.throw(q, qdot, box, windup_s=config.windup_s)
                    throw_seconds += time.perf_counter() - start
                    throw_cpu_seconds += time.process_time() - start_cpu
                    n_thrown += n
                    success, miss = out.success, out.miss_radial_m
                    ball = simulate_throws(out.release_position_m, out.release_velocity_mps, box)
                    free = ~out.contact_before_crossing & np.isfinite(out.miss_radial_m) \
                        & np.isfinite(ball.miss_radial_m)
                    landing_diff.extend(np.linalg.norm(
                        out.crossing_point_m[free] - ball.crossing_point_m[free], axis=1))
                    ballistic_agree.extend((ball.success == out.success).tolist())
                    speed = float(np.max(np.abs(jt.qdot)))
                    max_joint_speed = max(max_joint_speed, speed)
                    row.update({
                        "ballistic_success_rate": float(ball.success.mean()),
                        "planned_release_speed_mps": float(np.linalg.norm(
                            jt.release_velocity_mps)),
                        "planned_q_deg": np.degrees(jt.q).round(3).tolist(),
                        "planned_qdot_radps": jt.qdot.round(4).tolist(),
                        "max_joint_speed_radps": speed,
                    })
            for t in range(n_stored, n):
                store.add_trial(Trial(session_id, t, state, int(plan[state]), bool(success[t]),
                                      float(miss[t]) if np.isfinite(miss[t]) else None,
                                      None, None, None, None, {"thrown": thrown}))
            store.complete_session(session_id)
            advance(n)
            row["success_rate"] = float(success.mean())
            for inches in THRESHOLDS_IN:
                row[f"within_{inches}in"] = _within(miss, inches)
            es = expert_success[state]
            row["expert_success_rate"] = float(np.mean(es)) if es else float("nan")
            rows.append(row)
            all_success.extend(success.tolist())
            all_miss.extend(miss.tolist())

        logger.info("robot evaluate: coaching %d children (Jaco vs human)",
                    teach_cfg.n_trainees)
        coach_with_jaco(teach_cfg, panel, plan, library, scene, store, run_id, rng_seed,
                        lambda q, qdot, k, rng: _noisy(q, qdot, k, config, rng), advance)
        coaching = coaching_summary(store, run_id)
        all_miss_a = np.array(all_miss, dtype=float)
        robot = {"success_rate": float(np.mean(all_success)), "n_throws": len(all_success),
                 "n_states": len(config.states),
                 "n_states_without_plan": int(sum(plan[s] < 0 for s in config.states)),
                 "n_states_unreachable": n_unreachable,
                 "max_planned_joint_speed_radps": max_joint_speed,
                 "expert_success_rate": float(np.mean(
                     [v for s in config.states for v in expert_success[s]]))}
        for inches in THRESHOLDS_IN:
            robot[f"within_{inches}in"] = _within(all_miss_a, inches)
        robot["fig7"] = fig7_summary(rows)
        diff = np.array(landing_diff, dtype=float)
        physics = {
            "n_throws_compared": int(diff.size),
            "max_landing_difference_m": float(diff.max()) if diff.size else float("nan"),
            "mean_landing_difference_m": float(diff.mean()) if diff.size else float("nan"),
            "what": "MuJoCo's descending crossing of the ring height vs the ring-throw "
                    "ballistic solver's, same release state, throws that touched nothing first",
            "success_agreement": float(np.mean(ballistic_agree)) if ballistic_agree
            else float("nan"),
        }
        results = {
            "experiment": KIND,
            "by_state": rows,
            "robot": robot,
            "coaching": coaching,
            "fk_agreement": fk,
            "physics_agreement": physics,
            "throughput": {"mujoco_throws": n_thrown, "seconds": throw_seconds,
                           "cpu_seconds": throw_cpu_seconds,
                           "throws_per_second": n_thrown / throw_seconds
                           if throw_seconds else float("nan"),
                           "throws_per_cpu_second": n_thrown / throw_cpu_seconds
                           if throw_cpu_seconds else float("nan")},
            "teaching": {"n_visited_cells": len(library),
                         "n_actions": int(calibration.quantiser.n_actions),
                         "closed_loop_config": teach_cfg.to_dict()},
            "scene": {"box_half_width_m": js.BOX_HALF_WIDTH_M, "box_depth_m": js.BOX_DEPTH_M,
                      "plate_thickness_m": js.PLATE_THICKNESS_M,
                      "wall_thickness_m": js.WALL_THICKNESS_M,
                      "n_ring_segments": js.N_RING_SEGMENTS,
                      "timestep_s": float(scene.model.opt.timestep), "integrator": "RK4",
                      "robot_base_m": list(scene.robot.base_position_m),
                      "end_effector_site": js.END_EFFECTOR_SITE},
            "rng_seed": rng_seed,
            "config": config.to_dict(),
            "versions": rd.versions(),
            "seed_reported": {"source": SEED_REPORTED["source"],
                              "robot": SEED_REPORTED["robot"],
                              "coaching": SEED_REPORTED["coaching"],
                              "note": "Table V per state (robot, human trainer) and the "
                                      "text's 78 % in the box, 81 % within 6 in; Fig. 7 "
                                      "is drawn without its values in the text"},
        }
        results["figures"] = robot_figures(rows, robot, coaching, results["seed_reported"],
                                           run_dir, who="Jaco in MuJoCo")
        rd.write_json_exclusive(run_dir / RESULTS_FILENAME, results)
        store.set_status(run_id, "complete")
    return results
