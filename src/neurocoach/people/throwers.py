"""Simulated people who throw: expert players, an enacting robot or person, and children.

Every thrower acts through the same chain (seed 000, II.E-F): a release posture ``q``
(rad, shape (n, 5)) and joint velocities ``qdot`` (rad/s) of a :class:`HumanArm`
determine the palm's release position and velocity (the ball's initial state) and the
paper's 18-number action (shoulder, elbow, wrist positions and velocities).

How an expert throws
--------------------
1. Posture: the trunk yaws to the box's pan azimuth (as the robot's waist joint does,
   seed 000, II.E); shoulder, elbow and wrist take a fixed underarm-toss release
   posture (:data:`THROWING_POSTURE_DEG`).
2. Launch elevation: drawn uniformly from the expert's repertoire
   ``elevation_range_deg``, so experts differ in style, and within one expert low
   and high lobs (different quantised actions) have different success rates. Low
   lobs arrive flatter and suffer more from the opening's tilt.
3. Aim: :func:`aim_release_velocity` finds the release speed (with air drag) whose
   flight passes through the expert's aim point, the ring centre displaced by the
   expert's personal ``aim_bias_m``.
4. Joint velocities: least squares ``qdot = pinv(J) v`` with ``J`` the palm's 3 x 5
   Jacobian (the minimum-norm joint motion that gives the palm velocity ``v``).
5. Motor noise: Gaussian noise on every joint angle (rad) and signal-dependent,
   multiplicative noise on every joint velocity (a fraction of it), after Harris &
   Wolpert (1998), "Signal-dependent noise determines motor planning", Nature 394.

Calibration of the expert panel
-------------------------------
The paper does not give motor-noise figures; it reports that (58 +- 6) % of the
experts' throws were errors (seed 000, III.A). :func:`make_expert_panel`'s defaults
were tuned so that a panel of 10 experts throwing 50 times in each of the 36 states
(configurations drawn within the bins) succeeds in about 42 % of throws. Measured with
``make_expert_panel(10, numpy.random.default_rng(0))`` and ``default_rng(1)`` for the
configurations and throws: 0.428 overall; by distance 4 ft 0.749, 5 ft 0.471,
6 ft 0.294, 7 ft 0.200; by tilt bin 0.486, 0.432, 0.367; per expert 0.32-0.51 (SD 0.058,
the paper's +-6 %). Panels drawn with seeds 0-5 give 0.39-0.44 overall. Within 6 inches
(the paper's precision) the same throws land 1.00, 0.97, 0.87 and 0.76 of the time.

Robot and children
------------------
:func:`enact` performs given continuous throw parameters with execution noise; the
robot's default noise (:data:`ROBOT_EXECUTION_NOISE_RAD`,
:data:`ROBOT_EXECUTION_NOISE_FRACTION`) is a quarter of a median expert's, a choice
(the paper gives no figure) that reflects a position-controlled arm repeating a
stored command; it puts a perfectly aimed 40 deg lob into the box 1.00, 1.00, 0.99
and 0.94 of the time at 4, 5, 6 and 7 ft. A :class:`Trainee` (a child) imitates each
shown throw with imitation noise that shrinks over sessions along an exponential
learning curve
(Heathcote, Brown & Mewhort 2000, "The power law repealed: the case for an
exponential law of practice", Psychon. Bull. Rev. 7). A child imitating a
demonstrator who varies inherits that variation on top of its own noise, so a
demonstrator who repeats one throw is imitated better; no extra code is needed.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.people.arm import N_JOINTS, HumanArm, _as_joint_array
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    RingConfiguration,
    RingThrowGeometry,
    ring_centre_m,
    simulate_throws,
)

logger = logging.getLogger(__name__)

__all__ = [
    "THROWING_POSTURE_DEG",
    "ROBOT_EXECUTION_NOISE_RAD",
    "ROBOT_EXECUTION_NOISE_FRACTION",
    "PANEL_JOINT_NOISE_RAD",
    "PANEL_VELOCITY_NOISE_FRACTION",
    "Throw",
    "aim_release_velocity",
    "enact",
    "ExpertThrower",
    "make_expert_panel",
    "Trainee",
]

#: Release posture of shoulder flexion, shoulder abduction, elbow flexion and wrist
#: flexion (deg): an underarm toss released in front of the body at about hip height.
#: Our choice; the paper shows the gesture only in a photograph (Fig. 1).
THROWING_POSTURE_DEG: tuple[float, float, float, float] = (40.0, 10.0, 30.0, 10.0)

#: Median expert joint-angle noise (rad, SD per joint), tuned to the paper's error rate.
PANEL_JOINT_NOISE_RAD: float = 0.012
#: Median expert joint-velocity noise (fraction of each joint velocity, SD).
PANEL_VELOCITY_NOISE_FRACTION: float = 0.045
#: Robot execution noise on joint angles (rad, SD): a quarter of a median expert's.
ROBOT_EXECUTION_NOISE_RAD: float = PANEL_JOINT_NOISE_RAD / 4
#: Robot execution noise on joint velocities (fraction, SD): a quarter of a median expert's.
ROBOT_EXECUTION_NOISE_FRACTION: float = PANEL_VELOCITY_NOISE_FRACTION / 4


@dataclass(frozen=True)
class Throw:
    """A batch of throws as the arm performed them.

    Parameters
    ----------
    q : ndarray of shape (n, 5)
        Release posture (rad), joints as in :data:`neurocoach.people.arm.JOINT_NAMES`.
    qdot : ndarray of shape (n, 5)
        Joint angular velocities at release (rad/s).
    release_position_m : ndarray of shape (n, 3)
        Palm centre (ball) position at release, world frame (m).
    release_velocity_mps : ndarray of shape (n, 3)
        Palm centre (ball) velocity at release, world frame (m/s).
    action_vector : ndarray of shape (n, 18)
        Shoulder, elbow, wrist positions (m) then velocities (m/s), see
        :data:`neurocoach.people.arm.ACTION_DIMENSIONS`.
    """

    q: np.ndarray
    qdot: np.ndarray
    release_position_m: np.ndarray
    release_velocity_mps: np.ndarray
    action_vector: np.ndarray

    def __len__(self) -> int:
        return int(self.q.shape[0])

    @classmethod
    def from_joints(cls, arm: HumanArm, q, qdot) -> Throw:
        """Build the throw that posture ``q`` (n, 5) and velocities ``qdot`` (n, 5) give."""
        q = _as_joint_array("q", q)
        qdot = _as_joint_array("qdot", qdot)
        position, velocity = arm.release(q, qdot)
        return cls(q, qdot, position, velocity, arm.action_vector(q, qdot))


# --------------------------------------------------------------------------- aiming


def _aim_point_m(config: RingConfiguration, geometry, target_offset_m) -> np.ndarray:
    centre = ring_centre_m(config, geometry)
    if target_offset_m is None:
        return centre
    offset = np.broadcast_to(np.asarray(target_offset_m, dtype=float), (len(config), 2))
    along = np.stack([np.cos(config.pan_rad), np.sin(config.pan_rad)], axis=1)
    left = np.stack([-along[:, 1], along[:, 0]], axis=1)
    centre = centre.copy()
    centre[:, :2] += offset[:, :1] * along + offset[:, 1:] * left
    return centre


def aim_release_velocity(
    release_position_m,
    config: RingConfiguration,
    geometry: RingThrowGeometry,
    launch_elevation_rad,
    *,
    target_offset_m=None,
    tolerance_m: float = 1e-5,
    max_iterations: int = 30,
) -> np.ndarray:
    """Release velocities whose (dragged) flights descend through the ring centre.

    The velocity points along the horizontal azimuth from the release point to the
    aim point, at the given elevation; without spin or wind the flight stays in that
    vertical plane, so only the speed is solved for. The drag-free speed
    ``v^2 = g D^2 / (2 cos^2 e (dz + D tan e))`` starts a vectorised secant iteration
    (each step simulates the unconverged throws with :func:`simulate_throws`) that stops
    when the horizontal range error at the ring height is below ``tolerance_m``;
    four simulations for the default world (1e-5 m after the third secant step).

    Parameters
    ----------
    release_position_m : array-like of shape (n, 3)
        Ball position at release (m).
    config : RingConfiguration
        Box configurations (length n).
    geometry : RingThrowGeometry
        World constants (ring height, drag, gravity, integration step).
    launch_elevation_rad : array-like of shape (n,) or scalar
        Elevation of the release velocity above horizontal (rad), in (-pi/2, pi/2).
    target_offset_m : array-like of shape (n, 2) or (2,), optional
        Aim point offset from the ring centre (m): along the line of sight (away from
        the thrower) and to its left. Default: aim at the centre.
    tolerance_m : float, default 1e-5
        Convergence tolerance on the horizontal range at the ring height (m).
    max_iterations : int, default 30
        Secant iterations before giving up (a warning is logged for the rest).

    Returns
    -------
    ndarray of shape (n, 3)
        Release velocities (m/s).

    Raises
    ------
    InputError
        If a target cannot be reached at the given elevation (the launch line passes
        below it: ``dz + D tan e <= 0``).
    """
    p = np.asarray(release_position_m, dtype=float)
    if p.shape == (3,):
        p = p[None, :]
    if p.ndim != 2 or p.shape[1] != 3 or not np.all(np.isfinite(p)):
        raise InputError(
            f"release_position_m must be finite with shape (n, 3); got shape {p.shape}."
        )
    n = p.shape[0]
    if len(config) != n:
        raise InputError(f"config must have {n} configurations; got {len(config)}.")
    elevation = np.broadcast_to(np.asarray(launch_elevation_rad, dtype=float), (n,))
    if np.any(np.abs(elevation) >= np.pi / 2) or not np.all(np.isfinite(elevation)):
        raise InputError("launch_elevation_rad must lie in (-pi/2, pi/2).")
    check_float("tolerance_m", tolerance_m, min_value=0.0, min_inclusive=False)
    check_int("max_iterations", max_iterations, min_value=1)

    target = _aim_point_m(config, geometry, target_offset_m)
    delta = target[:, :2] - p[:, :2]
    dist = np.hypot(delta[:, 0], delta[:, 1])
    if np.any(dist <= 0):
        raise InputError("release_position_m must not lie above the aim point.")
    heading = delta / dist[:, None]
    drop = p[:, 2] - geometry.ring_height_m
    lift = drop + dist * np.tan(elevation)
    if np.any(lift <= 0):
        raise InputError(
            "launch_elevation_rad too low: the launch line passes below the aim point for "
            f"{int(np.sum(lift <= 0))} throw(s)."
        )
    direction = np.concatenate(
        [heading * np.cos(elevation)[:, None], np.sin(elevation)[:, None]], axis=1
    )

    def range_error(index: np.ndarray, speed: np.ndarray) -> np.ndarray:
        out = simulate_throws(
            p[index], speed[:, None] * direction[index], config.subset(index), geometry
        )
        travelled = np.einsum(
            "ij,ij->i", out.crossing_point_m[:, :2] - p[index, :2], heading[index]
        )
        return np.where(np.isfinite(travelled), travelled - dist[index], -dist[index])

    speed = np.sqrt(geometry.gravity_mps2 * dist**2 / (2 * np.cos(elevation) ** 2 * lift))
    everyone = np.arange(n)
    err = range_error(everyone, speed)
    todo = everyone[np.abs(err) >= tolerance_m]
    prev_speed, prev_err = speed[todo], err[todo]
    # drag shortens the flight, so the second point is a little faster
    speed[todo] = prev_speed * (1.0 + 0.02)
    for _ in range(max_iterations):
        if todo.size == 0:
            break
        err_now = range_error(todo, speed[todo])
        keep = np.abs(err_now) >= tolerance_m
        slope = (err_now - prev_err) / (speed[todo] - prev_speed)
        ok = np.isfinite(slope) & (slope > 0)
        new = np.where(
            ok, speed[todo] - err_now / np.where(ok, slope, 1.0), speed[todo] * 1.1
        )
        new = np.clip(new, 0.5 * speed[todo], 2.0 * speed[todo])
        prev_speed, prev_err = speed[todo][keep], err_now[keep]
        speed[todo[keep]] = new[keep]
        todo = todo[keep]
    if todo.size:
        logger.warning(
            "aim_release_velocity: %d of %d throws did not converge to %g m",
            todo.size, n, tolerance_m,
        )
    return speed[:, None] * direction


# --------------------------------------------------------------------------- enacting


def enact(
    q,
    qdot,
    arm: HumanArm,
    execution_noise_rad: float = ROBOT_EXECUTION_NOISE_RAD,
    execution_noise_fraction: float = ROBOT_EXECUTION_NOISE_FRACTION,
    rng: np.random.Generator | None = None,
) -> Throw:
    """Perform given throw parameters with execution noise.

    Parameters
    ----------
    q : array-like of shape (n, 5)
        Commanded release posture (rad).
    qdot : array-like of shape (n, 5)
        Commanded joint velocities (rad/s).
    arm : HumanArm
        The kinematics that performs it.
    execution_noise_rad : float, default ROBOT_EXECUTION_NOISE_RAD
        SD of the Gaussian noise added to each joint angle (rad).
    execution_noise_fraction : float, default ROBOT_EXECUTION_NOISE_FRACTION
        SD of the multiplicative noise on each joint velocity (fraction).
    rng : numpy.random.Generator, optional
        Needed unless both noises are zero.

    Returns
    -------
    Throw
        The throw performed; with zero noise, exactly the commanded one.
    """
    q = _as_joint_array("q", q)
    qdot = _as_joint_array("qdot", qdot)
    if qdot.shape != q.shape:
        raise InputError(f"qdot must have the shape of q {q.shape}; got {qdot.shape}.")
    sd_q = check_float("execution_noise_rad", execution_noise_rad, min_value=0.0)
    sd_f = check_float("execution_noise_fraction", execution_noise_fraction, min_value=0.0)
    if sd_q > 0 or sd_f > 0:
        if not isinstance(rng, np.random.Generator):
            raise InputError(f"rng must be a numpy.random.Generator; got {rng!r}.")
        q = q + sd_q * rng.standard_normal(q.shape)
        qdot = qdot * (1.0 + sd_f * rng.standard_normal(qdot.shape))
    return Throw.from_joints(arm, q, qdot)


# --------------------------------------------------------------------------- experts


def _release_posture(pan_rad: np.ndarray, posture_deg) -> np.ndarray:
    q = np.empty((pan_rad.shape[0], N_JOINTS))
    q[:, 0] = pan_rad
    q[:, 1:] = np.radians(np.asarray(posture_deg, dtype=float))
    return q


@dataclass(frozen=True)
class ExpertThrower:
    """An experienced player (seed 000's trainer): a style, a bias and motor noise.

    Parameters
    ----------
    height_m : float, default 1.75
        Body height (m); sizes the arm (Winter 2009 fractions).
    joint_noise_rad : float, default PANEL_JOINT_NOISE_RAD (0.012)
        SD of the Gaussian motor noise on each joint angle (rad).
    velocity_noise_fraction : float, default PANEL_VELOCITY_NOISE_FRACTION (0.045)
        SD of the multiplicative motor noise on each joint velocity (fraction).
    aim_bias_m : tuple of float, default (0.0, 0.0)
        Personal aim-point offset from the ring centre (m): along the line of sight
        (away) and to its left.
    elevation_range_deg : tuple of float, default (25.0, 45.0)
        The repertoire of launch elevations (deg); each throw draws uniformly from it.
    posture_deg : tuple of float, default THROWING_POSTURE_DEG
        Release posture of shoulder flexion, abduction, elbow and wrist flexion (deg).

    Notes
    -----
    All values are model choices tuned to the paper's overall error rate; see the
    module docstring.
    """

    height_m: float = 1.75
    joint_noise_rad: float = PANEL_JOINT_NOISE_RAD
    velocity_noise_fraction: float = PANEL_VELOCITY_NOISE_FRACTION
    aim_bias_m: tuple[float, float] = (0.0, 0.0)
    elevation_range_deg: tuple[float, float] = (25.0, 45.0)
    posture_deg: tuple[float, float, float, float] = THROWING_POSTURE_DEG

    def __post_init__(self) -> None:
        check_float("joint_noise_rad", self.joint_noise_rad, min_value=0.0)
        check_float("velocity_noise_fraction", self.velocity_noise_fraction, min_value=0.0)
        lo, hi = self.elevation_range_deg
        check_float("elevation_range_deg[0]", lo, min_value=0.0, max_value=80.0)
        check_float("elevation_range_deg[1]", hi, min_value=lo, max_value=80.0)
        if len(self.aim_bias_m) != 2 or len(self.posture_deg) != N_JOINTS - 1:
            raise InputError("aim_bias_m needs 2 values and posture_deg 4 values.")
        HumanArm(self.height_m)  # validates the height

    @property
    def arm(self) -> HumanArm:
        """The expert's arm kinematics."""
        return HumanArm(self.height_m)

    def intended_throw(
        self,
        config: RingConfiguration,
        launch_elevation_rad,
        geometry: RingThrowGeometry = DEFAULT_GEOMETRY,
    ) -> Throw:
        """The noiseless throw the expert means to make at each configuration.

        Parameters
        ----------
        config : RingConfiguration
            Box configurations (length n).
        launch_elevation_rad : array-like of shape (n,) or scalar
            Launch elevations (rad).
        geometry : RingThrowGeometry, default DEFAULT_GEOMETRY
            World constants.
        """
        arm = self.arm
        q = _release_posture(config.pan_rad, self.posture_deg)
        position, _ = arm.release(q, np.zeros_like(q))
        velocity = aim_release_velocity(
            position, config, geometry, launch_elevation_rad, target_offset_m=self.aim_bias_m
        )
        qdot = np.einsum("nij,nj->ni", np.linalg.pinv(arm.palm_jacobian(q)), velocity)
        return Throw.from_joints(arm, q, qdot)

    def throw(
        self,
        config: RingConfiguration,
        rng: np.random.Generator,
        geometry: RingThrowGeometry = DEFAULT_GEOMETRY,
    ) -> Throw:
        """Throw once at each configuration, with the expert's style and motor noise.

        Parameters
        ----------
        config : RingConfiguration
            Box configurations (length n).
        rng : numpy.random.Generator
            Source of the elevation draws and of the motor noise.
        geometry : RingThrowGeometry, default DEFAULT_GEOMETRY
            World constants.

        Returns
        -------
        Throw
        """
        lo, hi = np.radians(self.elevation_range_deg)
        elevation = rng.uniform(lo, hi, len(config))
        planned = self.intended_throw(config, elevation, geometry)
        return enact(
            planned.q, planned.qdot, self.arm,
            self.joint_noise_rad, self.velocity_noise_fraction, rng,
        )


def make_expert_panel(
    n_experts: int,
    rng: np.random.Generator,
    *,
    joint_noise_rad: float = PANEL_JOINT_NOISE_RAD,
    velocity_noise_fraction: float = PANEL_VELOCITY_NOISE_FRACTION,
    skill_spread: float = 0.1,
    aim_bias_sd_m: float = 0.015,
    elevation_centre_range_deg: tuple[float, float] = (30.0, 45.0),
    elevation_width_deg: float = 20.0,
    height_mean_m: float = 1.65,
    height_sd_m: float = 0.07,
) -> list[ExpertThrower]:
    """Draw a panel of experts who differ in skill and style.

    Parameters
    ----------
    n_experts : int
        Panel size (the paper has 10).
    rng : numpy.random.Generator
        Source of randomness.
    joint_noise_rad : float, default 0.012
        Median joint-angle noise (rad); each expert's is log-normal around it.
    velocity_noise_fraction : float, default 0.045
        Median joint-velocity noise (fraction); log-normal around it.
    skill_spread : float, default 0.1
        SD of the log of each noise across experts (0.1: about +-10 %), small because
        the paper finds error counts "comparable across the experienced players".
    aim_bias_sd_m : float, default 0.015
        SD of each component of the personal aim bias (m).
    elevation_centre_range_deg : tuple of float, default (30, 45)
        Each expert's preferred elevation is uniform in this range (deg).
    elevation_width_deg : float, default 20
        Width of each expert's elevation repertoire around its centre (deg).
    height_mean_m, height_sd_m : float, default 1.65, 0.07
        Body height distribution (m): adult men of India, NCD Risk Factor
        Collaboration (2016), "A century of trends in adult human height", eLife 5,
        (the paper's experts are from West Bengal); clipped to [1.50, 1.90] m.

    Returns
    -------
    list of ExpertThrower
    """
    n = check_int("n_experts", n_experts, min_value=1)
    check_float("skill_spread", skill_spread, min_value=0.0)
    check_float("aim_bias_sd_m", aim_bias_sd_m, min_value=0.0)
    check_float("elevation_width_deg", elevation_width_deg, min_value=0.0, max_value=40.0)
    lo, hi = elevation_centre_range_deg
    check_float("elevation_centre_range_deg[0]", lo, min_value=elevation_width_deg / 2)
    check_float("elevation_centre_range_deg[1]", hi, min_value=lo,
                max_value=80.0 - elevation_width_deg / 2)
    joint_noise = joint_noise_rad * np.exp(skill_spread * rng.standard_normal(n))
    velocity_noise = velocity_noise_fraction * np.exp(skill_spread * rng.standard_normal(n))
    bias = aim_bias_sd_m * rng.standard_normal((n, 2))
    centre = rng.uniform(lo, hi, n)
    height = np.clip(height_mean_m + height_sd_m * rng.standard_normal(n), 1.50, 1.90)
    half = elevation_width_deg / 2
    panel = [
        ExpertThrower(
            height_m=float(height[i]),
            joint_noise_rad=float(joint_noise[i]),
            velocity_noise_fraction=float(velocity_noise[i]),
            aim_bias_m=(float(bias[i, 0]), float(bias[i, 1])),
            elevation_range_deg=(float(centre[i] - half), float(centre[i] + half)),
        )
        for i in range(n)
    ]
    logger.debug("expert panel: %s", panel)
    return panel


# --------------------------------------------------------------------------- children


@dataclass(frozen=True)
class Trainee:
    """A child (8-10 years in seed 000, IV.C) who learns by imitating shown throws.

    Imitation noise falls with practice along an exponential learning curve,
    ``noise(s) = floor + (initial - floor) * exp(-s / tau)`` for session ``s``.

    Parameters
    ----------
    initial_joint_noise_rad : float, default 0.05
        Joint-angle imitation noise in the first session (rad, SD): about four times a
        median expert's motor noise. A model choice.
    floor_joint_noise_rad : float, default PANEL_JOINT_NOISE_RAD (0.012)
        Noise after long practice (rad): that of a median expert.
    initial_velocity_noise_fraction : float, default 0.15
        Joint-velocity imitation noise in the first session (fraction, SD).
    floor_velocity_noise_fraction : float, default PANEL_VELOCITY_NOISE_FRACTION (0.045)
        Joint-velocity noise after long practice (fraction).
    learning_time_constant_sessions : float, default 8.0
        ``tau``, sessions for the excess noise to fall by a factor e; by the last
        of the paper's 36 sessions (index 35) the excess is 1.3 % of its initial value.
    arm : HumanArm, default HumanArm()
        The arm the imitation runs on. It keeps the demonstrator's default size: a
        child scales a shown movement to its own body, which we do not model, so the
        imitated throw reproduces the demonstration's ball flight up to the noise.
    """

    initial_joint_noise_rad: float = 0.05
    floor_joint_noise_rad: float = PANEL_JOINT_NOISE_RAD
    initial_velocity_noise_fraction: float = 0.15
    floor_velocity_noise_fraction: float = PANEL_VELOCITY_NOISE_FRACTION
    learning_time_constant_sessions: float = 8.0
    arm: HumanArm = field(default_factory=HumanArm)

    def __post_init__(self) -> None:
        check_float("floor_joint_noise_rad", self.floor_joint_noise_rad, min_value=0.0)
        check_float("initial_joint_noise_rad", self.initial_joint_noise_rad,
                    min_value=self.floor_joint_noise_rad)
        check_float("floor_velocity_noise_fraction", self.floor_velocity_noise_fraction,
                    min_value=0.0)
        check_float("initial_velocity_noise_fraction", self.initial_velocity_noise_fraction,
                    min_value=self.floor_velocity_noise_fraction)
        check_float("learning_time_constant_sessions", self.learning_time_constant_sessions,
                    min_value=0.0, min_inclusive=False)

    def imitation_noise(self, session_index: int) -> tuple[float, float]:
        """Joint-angle noise (rad) and joint-velocity noise (fraction) in a session.

        Parameters
        ----------
        session_index : int
            Session number, 0 for the first.
        """
        s = check_int("session_index", session_index, min_value=0)
        decay = np.exp(-s / self.learning_time_constant_sessions)
        joint = self.floor_joint_noise_rad + (
            self.initial_joint_noise_rad - self.floor_joint_noise_rad) * decay
        velocity = self.floor_velocity_noise_fraction + (
            self.initial_velocity_noise_fraction - self.floor_velocity_noise_fraction) * decay
        return float(joint), float(velocity)

    def imitate(
        self, demo_q, demo_qdot, session_index: int, rng: np.random.Generator
    ) -> Throw:
        """Imitate shown throws, one imitation per shown throw.

        Parameters
        ----------
        demo_q : array-like of shape (n, 5)
            Demonstrated release postures (rad).
        demo_qdot : array-like of shape (n, 5)
            Demonstrated joint velocities (rad/s).
        session_index : int
            Session number (0 first); sets the imitation noise.
        rng : numpy.random.Generator
            Source of the imitation noise.

        Returns
        -------
        Throw
        """
        joint, velocity = self.imitation_noise(session_index)
        return enact(demo_q, demo_qdot, self.arm, joint, velocity, rng)
