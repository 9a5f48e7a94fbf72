"""Retargeting a demonstrated throw onto another arm: match the ball's release.

Experts differ in body size, so the same joint angles on the robot's arm (or a child's)
would release the ball elsewhere. What matters for the throw is the palm's position and
velocity at release (the ball leaves the hand with the hand's velocity), so a shown
throw is retargeted by inverse kinematics: damped least squares on the joint angles
(Wampler 1986; Buss 2004, "Introduction to inverse kinematics with Jacobian transpose,
pseudoinverse and damped least squares methods") from the demonstrated posture until the
palm sits at the demonstrated release point, then ``qdot = J(q)^+ v`` for the release
velocity. Written by hand: a few lines over the arm's analytic Jacobian, where ikpy would
need its own URDF chain of the same arm.
"""

from __future__ import annotations

import numpy as np

from neurocoach.people.arm import HumanArm

#: The robot's arm in the closed loop and the learner comparison: the 5-joint model at
#: the default 1.75 m body size (the Jaco in MuJoCo is :mod:`neurocoach.robot.jaco`).
ROBOT_ARM = HumanArm()


def retarget(
    arm: HumanArm,
    q_start: np.ndarray,
    release_position_m: np.ndarray,
    release_velocity_mps: np.ndarray,
    *,
    damping: float = 1e-3,
    iterations: int = 50,
    tolerance_m: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and velocities that release the ball at a given state.

    Parameters
    ----------
    arm : HumanArm
        The arm that will perform the throw.
    q_start : ndarray of shape (n, 5)
        Initial guess (rad), usually the demonstrator's posture.
    release_position_m, release_velocity_mps : ndarray of shape (n, 3)
        The palm's position (m) and velocity (m/s) to reproduce.
    damping : float
        Damped-least-squares factor ``lambda`` (m) of ``dq = J^T (J J^T + lambda^2 I)^-1 e``.
    iterations : int
        Newton-style steps at most.
    tolerance_m : float
        Stop once every palm is this close to its target.

    Returns
    -------
    q : ndarray of shape (n, 5)
        Posture whose palm is at ``release_position_m`` (within the arm's reach).
    qdot : ndarray of shape (n, 5)
        Least-norm joint velocities giving ``release_velocity_mps`` at that posture.
    """
    q = np.array(q_start, dtype=float, ndmin=2)
    target = np.array(release_position_m, dtype=float, ndmin=2)
    eye = np.eye(3) * damping**2
    for _ in range(iterations):
        error = target - arm.junction_positions_m(q)[:, 3]
        if np.all(np.linalg.norm(error, axis=1) < tolerance_m):
            break
        jac = arm.palm_jacobian(q)
        step = np.linalg.solve(jac @ np.swapaxes(jac, 1, 2) + eye, error[..., None])
        q = q + (np.swapaxes(jac, 1, 2) @ step)[..., 0]
    jac = arm.palm_jacobian(q)
    velocity = np.array(release_velocity_mps, dtype=float, ndmin=2)
    qdot = (np.linalg.pinv(jac) @ velocity[..., None])[..., 0]
    return q, qdot


def joints_from_junctions(
    arm: HumanArm,
    action_vector: np.ndarray,
    q_start: np.ndarray,
    *,
    damping: float = 1e-3,
    iterations: int = 50,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint angles and velocities closest to an 18-number junction action.

    Parameters
    ----------
    arm : HumanArm
        The arm that will perform it.
    action_vector : ndarray of shape (n, 18)
        Shoulder, elbow, wrist positions (m) then velocities (m/s), as
        :meth:`HumanArm.action_vector` orders them (for example a quantiser cell's
        centre, which no arm may reach exactly).
    q_start : ndarray of shape (n, 5)
        Initial posture (rad).

    Returns
    -------
    q, qdot : ndarray of shape (n, 5)
        Damped least squares fit of the nine junction coordinates, then the
        least-squares joint velocities for the nine junction velocities.
    """
    target = np.array(action_vector, dtype=float, ndmin=2)
    positions, velocities = target[:, :9], target[:, 9:]
    q = np.array(q_start, dtype=float, ndmin=2)
    eye = np.eye(9) * damping**2
    for _ in range(iterations):
        error = positions - arm.junction_positions_m(q)[:, :3].reshape(-1, 9)
        jac = arm.junction_jacobians(q)[:, :3].reshape(-1, 9, 5)
        step = np.linalg.solve(jac @ np.swapaxes(jac, 1, 2) + eye, error[..., None])
        q = q + (np.swapaxes(jac, 1, 2) @ step)[..., 0]
    q = arm.clip_to_limits(q)
    jac = arm.junction_jacobians(q)[:, :3].reshape(-1, 9, 5)
    qdot = (np.linalg.pinv(jac) @ velocities[..., None])[..., 0]
    return q, qdot
