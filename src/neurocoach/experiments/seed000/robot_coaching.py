"""Seed 000's Table VI with the Jaco as the coach: children imitate its MuJoCo throws.

The closed loop (:func:`neurocoach.experiments.seed000.study.coach`) lets children imitate
the joint motion of a robot that has a human arm's kinematics. The Jaco has other
joints, so a child cannot copy its joint angles; what a child sees is the ball leave
the hand. Here every robot-coached throw goes:

1. the Jaco throws the planned cell's mean throw (turned to the session's pan by its
   waist, :func:`neurocoach.robot.jaco.throw_to_joints`) with its execution noise, in
   MuJoCo (:class:`neurocoach.robot.jaco_scene.JacoThrowScene`);
2. the child maps the release MuJoCo computed (position and velocity of the ball)
   onto its own arm (:func:`neurocoach.robot.imitation.retarget`, starting from the
   cell's human posture) and imitates that joint motion with its session's imitation
   noise (:class:`neurocoach.people.throwers.Trainee`);
3. the child's ball flies in the ring-throw world (the child is a person, not a
   MuJoCo body).

The human-coached condition is the closed loop's: the child imitates the trainer's
own throws. Children, their session order, boxes and streams are the closed loop's
(``COACHING`` phase of :mod:`neurocoach.experiments.seed000.study`), so the human-coached
column is the closed loop's and only the coach differs. Results use the closed loop's
Table VI summary (:func:`neurocoach.experiments.seed000.summary.coaching_summary`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import numpy as np

from neurocoach._validate import InputError
from neurocoach.experiments.seed000 import study as s0
from neurocoach.people.arm import HumanArm
from neurocoach.robot.imitation import retarget
from neurocoach.robot.jaco import throw_to_joints

__all__ = ["coach_with_jaco"]

logger = logging.getLogger(__name__)


def coach_with_jaco(teach_cfg, panel, plan: np.ndarray, library, scene, store, run_id: int,
                    rng_seed: int, noisy: Callable, advance: Callable[[int], None]) -> int:
    """Run the coaching sessions with the Jaco as the robot coach; returns throws made.

    The sessions are the closed loop's (:func:`neurocoach.experiments.seed000.study.coach`);
    only what the robot shows is the Jaco's.

    Parameters
    ----------
    teach_cfg : Seed000Config
        The closed loop's settings (``n_trainees``, ``coaching_throws_per_session``).
    panel : Panel
        The closed loop's experts (the human trainers).
    plan : ndarray of int, shape (36,)
        The planned action per state (-1: none).
    library : ThrowLibrary
        Mean throw per visited cell.
    scene : JacoThrowScene
    store : RunStore
        Sessions ``coaching-robot`` and ``coaching-human`` are committed to it.
    run_id : int
    rng_seed : int
    noisy : callable
        ``noisy(q, qdot, n, rng) -> (q (n, 6), qdot (n, 6))``, the Jaco's execution noise.
    advance : callable
        Progress, in throws.
    """
    arm = HumanArm()  # the robot-coached child imitates on the demonstrator's body size
    jaco_throws = 0

    def jaco_shows(state: int, box, rng: np.random.Generator):
        nonlocal jaco_throws
        if plan[state] < 0:
            return None
        mean = library.throw_for(state, int(plan[state]))
        pan = float(box.pan_rad[0])
        try:
            jt = throw_to_joints(mean, pan)
        except InputError:
            return None  # the robot cannot show this throw
        n = len(box.pan_rad)
        q, qdot = noisy(jt.q, jt.qdot, n, rng)
        shown = scene.throw(q, qdot, box)
        jaco_throws += n
        start = np.repeat(mean.rotated(pan).q[None], n, axis=0)
        return retarget(arm, start, shown.release_position_m, shown.release_velocity_mps)

    s0.coach(teach_cfg, panel, plan, library, store, run_id, rng_seed, advance,
             robot_shows=jaco_shows)
    logger.info("coaching: %d children, %d Jaco demonstrations", teach_cfg.n_trainees,
                jaco_throws)
    return jaco_throws
