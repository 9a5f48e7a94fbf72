"""Physical constants and textbook ball dynamics of PrecisionBall (seed 002), frozen for v0.

Every number the environment uses lives here with its source; the scene
(:mod:`neurocoach.world.precision_ball.scene`) turns them into MJCF. Changing any of
them changes the task: that is a new environment version.

Balls (seed 002, Section IV)
----------------------------
================  ==========================  ===============================
``ball=``         red / blue balls            jack (pallino)
================  ==========================  ===============================
``"default"``     920 g, 0.110 m diameter     275 g, 0.110 m (the seed's default)
``"bocce"``       920 g, 0.110 m              0.050 m; 86.4 g (see below)
``"boccia"``      275 g, 0.135 m              275 g, 0.135 m
================  ==========================  ===============================

The seed gives the bocce pallino's diameter only ("no weight is defined"); we give it
the density of the 920 g bocce ball, ``0.920 kg * (0.05 / 0.11) ** 3 = 86.4 g``.

Court friction and rolling resistance
-------------------------------------
``friction`` is the court's sliding (tangential) friction coefficient, the seed's
Table I variable: 0.1 (wood, the seed's default), 0.4, 0.7 and 1.0. Sliding friction
alone cannot stop a ball that rolls without slipping, so the court also has a
*rolling resistance* ``C_rr`` (dimensionless: resisting torque = ``C_rr * R * N``),
0.04 by default. A ball rolling on it decelerates at ``(5/7) C_rr g = 0.28 m/s^2``,
about that of a lawn-bowls green (a bowl rolls 27 m in about 13 s there: 0.32 m/s^2)
and slow enough that a ball struck at the gripper's top speed (about 1 m/s) from the
robot's reach travels 0.94 m (friction 1.0) to 1.16 m (friction 0.1): the rest of
the court. It stops 2.5-2.8 s after the strike, within the 4 s time limit.

Textbook model (rigid solid sphere, radius R, struck at its centre height so it
starts sliding without spin): it skids with deceleration ``mu g`` while friction spins
it up, and rolls from speed ``5/7 v0`` on, after the skid time ``2 v0 / (7 mu g)``
and skid distance ``12 v0^2 / (49 mu g)``; rolling, it decelerates at
``(5/7) C_rr g`` (the resisting torque acts on ``I + m R^2 = 7/5 m R^2``). A ball
already rolling at ``v`` stops after ``7 v^2 / (10 C_rr g)``.

MuJoCo models rolling resistance as the rolling components of a ``condim=6`` contact.
Its elliptic friction cone bounds sliding force and rolling torque *together*,
``(f/mu)^2 + (tau/mu_r)^2 <= N^2``, while the textbook bounds them separately; the
static friction a rolling ball needs, ``f = (5/7) C_rr N``, therefore takes a share of
the cone. :func:`mujoco_rolling_coefficient` scales ``mu_r`` by
``1 / sqrt(1 - (5 C_rr / (7 mu))^2)`` to give back the textbook torque (4 % at
friction 0.1, under 0.3 % at 0.4 and above). With it, elliptic cones and an
impedance ratio of 10 (friction 10 times stiffer than the normal direction, which
removes MuJoCo's soft creep at low speed) the simulated stopping distances match the
textbook within 5 % for all four frictions and all three ball types
(``tests/test_precision_ball_physics.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType

from neurocoach._validate import InputError, check_float, check_int, check_option

__all__ = [
    "ACTION_PERIOD_S",
    "BALL_BALL_FRICTION",
    "BALL_SETS",
    "BallSet",
    "BallSpec",
    "COURT_FRICTIONS",
    "DEFAULT_BALL",
    "DEFAULT_FRICTION",
    "FRICTION_IMPEDANCE_RATIO",
    "GRAVITY_MPS2",
    "HOLD_ACTIONS",
    "HOLD_SIM_STEPS",
    "MAX_GRIPPER_STEP_M",
    "REPEAT_TOUCH_PENALTY",
    "ROLLING_RESISTANCE",
    "SIM_TIMESTEP_S",
    "STAGES",
    "SUBSTEPS_PER_ACTION",
    "SURFACE_GAP_THRESHOLD_M",
    "TIME_LIMIT_STEPS",
    "check_ball",
    "check_friction",
    "check_rolling_resistance",
    "check_stage",
    "launch_speed_for_distance",
    "mujoco_rolling_coefficient",
    "rolling_deceleration",
    "rolling_stop_distance",
    "struck_stop_distance",
]

#: Standard gravity (m/s^2), as in MuJoCo's default ``<option gravity>``.
GRAVITY_MPS2 = 9.81
#: Simulator timestep (s): FetchSlide's ``<option timestep="0.002">``.
SIM_TIMESTEP_S = 0.002
#: Simulator steps one action is held for (seed IV: "0.05 seconds (equivalent to 25
#: succeeding simulator steps)").
SUBSTEPS_PER_ACTION = 25
#: Duration of one action (s): 25 x 0.002 s.
ACTION_PERIOD_S = SUBSTEPS_PER_ACTION * SIM_TIMESTEP_S
#: Largest gripper displacement one action asks for (m): FetchSlide's
#: ``pos_ctrl *= 0.05``, so an action of 1 asks for 5 cm in 0.05 s.
MAX_GRIPPER_STEP_M = 0.05
#: Success threshold (m), the seed's 0.05 m, measured between surfaces (see the env).
SURFACE_GAP_THRESHOLD_M = 0.05
#: Penalty for a second action on the same red ball (seed IV), and for touching a
#: ball that is not the robot's ball in play (our rule, see the env).
REPEAT_TOUCH_PENALTY = -50.0
#: The seed's "0 +- 0.05 m for more than 50 timesteps": simulator steps (its
#: "2000 timesteps" are 4 s, so its timesteps are the simulator's).
HOLD_SIM_STEPS = 50
#: The same hold in actions: 50 / 25 = 2 consecutive actions.
HOLD_ACTIONS = HOLD_SIM_STEPS // SUBSTEPS_PER_ACTION
#: Time limit in actions: the seed's "four seconds ... (2000 timesteps)" = 80 actions.
TIME_LIMIT_STEPS = 2000 // SUBSTEPS_PER_ACTION
#: The three stages (seed V): 1 reach the red ball, 2 throw it to a jack within
#: reach, 3 throw it to a jack anywhere on the court.
STAGES = (1, 2, 3)
#: The court frictions of the seed's Table I.
COURT_FRICTIONS = (0.1, 0.4, 0.7, 1.0)
#: The seed's default court: wood, friction 0.1.
DEFAULT_FRICTION = 0.1
#: Court rolling resistance C_rr (dimensionless), see the module docstring.
ROLLING_RESISTANCE = 0.04
#: Sliding friction between two balls and between a ball and the robot's links
#: (hard plastic or leather on plastic, 0.2-0.4 in engineering tables; MuJoCo takes
#: the larger of the two geoms' values, so the fingers' 1.0 wins against the robot).
BALL_BALL_FRICTION = 0.3
#: MuJoCo ``impratio`` for the scene: frictional constraints 10 times stiffer than the
#: normal one, so a rolling ball does not creep on after the textbook stop.
FRICTION_IMPEDANCE_RATIO = 10.0
#: Name of the default ball set.
DEFAULT_BALL = "default"


@dataclass(frozen=True)
class BallSpec:
    """One kind of ball.

    Parameters
    ----------
    mass_kg : float
        Mass (kg).
    diameter_m : float
        Diameter (m).
    """

    mass_kg: float
    diameter_m: float

    @property
    def radius_m(self) -> float:
        """Radius (m)."""
        return self.diameter_m / 2.0


@dataclass(frozen=True)
class BallSet:
    """The balls of one game: the players' (red and blue) balls and the jack.

    Parameters
    ----------
    player : BallSpec
        Red (robot) and blue (opponent) balls.
    jack : BallSpec
        The white target ball.
    description : str
        Where the numbers come from.
    """

    player: BallSpec
    jack: BallSpec
    description: str


_BOCCE_BALL = BallSpec(mass_kg=0.920, diameter_m=0.110)
_BOCCE_JACK_DIAMETER_M = 0.050
_BOCCE_JACK = BallSpec(
    mass_kg=_BOCCE_BALL.mass_kg * (_BOCCE_JACK_DIAMETER_M / _BOCCE_BALL.diameter_m) ** 3,
    diameter_m=_BOCCE_JACK_DIAMETER_M,
)
_BOCCIA_BALL = BallSpec(mass_kg=0.275, diameter_m=0.135)

#: The ball sets ``ball=`` selects (read-only mapping).
BALL_SETS = MappingProxyType(
    {
        "default": BallSet(
            player=_BOCCE_BALL,
            jack=BallSpec(mass_kg=0.275, diameter_m=0.110),
            description="seed IV default: red/blue 920 g, 0.11 m; jack 0.11 m, 275 g",
        ),
        "bocce": BallSet(
            player=_BOCCE_BALL,
            jack=_BOCCE_JACK,
            description="bocce: 920 g, 0.11 m balls; 0.05 m pallino of the balls' density",
        ),
        "boccia": BallSet(
            player=_BOCCIA_BALL,
            jack=_BOCCIA_BALL,
            description="boccia: all balls, jack included, 275 g and 0.135 m",
        ),
    }
)


def check_ball(ball: str) -> BallSet:
    """Return the :class:`BallSet` named ``ball``, else raise :class:`InputError`."""
    check_option("ball", ball, tuple(BALL_SETS))
    return BALL_SETS[ball]


def check_friction(friction: float) -> float:
    """Return the court friction as a float in (0, 2], else raise :class:`InputError`."""
    return check_float("friction", friction, min_value=0.0, max_value=2.0,
                       min_inclusive=False)


def check_rolling_resistance(rolling_resistance: float) -> float:
    """Return C_rr as a float in (0, 0.2], else raise :class:`InputError`."""
    return check_float("rolling_resistance", rolling_resistance, min_value=0.0,
                       max_value=0.2, min_inclusive=False)


def check_stage(stage: int) -> int:
    """Return ``stage`` as an int in [1, 3], else raise :class:`InputError`."""
    return check_int("stage", stage, min_value=STAGES[0], max_value=STAGES[-1])


def rolling_deceleration(rolling_resistance: float) -> float:
    """Deceleration (m/s^2) of a solid sphere rolling without slipping: (5/7) C_rr g."""
    return 5.0 / 7.0 * rolling_resistance * GRAVITY_MPS2


def rolling_stop_distance(speed_mps: float, rolling_resistance: float) -> float:
    """Distance (m) a sphere rolling at ``speed_mps`` travels before it stops."""
    return speed_mps**2 / (2.0 * rolling_deceleration(rolling_resistance))


def struck_stop_distance(speed_mps: float, friction: float, rolling_resistance: float) -> float:
    """Distance (m) a sphere struck at centre height (sliding, no spin) travels.

    Skid at ``friction * g`` until it rolls at ``5/7`` of ``speed_mps``, then roll to a
    stop (rolling resistance neglected during the skid, as MuJoCo's friction cone does
    while the contact slides).
    """
    skid = 12.0 * speed_mps**2 / (49.0 * friction * GRAVITY_MPS2)
    return skid + rolling_stop_distance(5.0 / 7.0 * speed_mps, rolling_resistance)


def launch_speed_for_distance(distance_m: float, friction: float,
                              rolling_resistance: float) -> float:
    """Launch speed (m/s) for which :func:`struck_stop_distance` equals ``distance_m``."""
    if distance_m < 0:
        raise InputError(f"distance_m must lie in [0, inf); got {distance_m:g}.")
    per_speed2 = struck_stop_distance(1.0, friction, rolling_resistance)
    return math.sqrt(distance_m / per_speed2)


def mujoco_rolling_coefficient(rolling_resistance: float, radius_m: float,
                               friction: float) -> float:
    """MuJoCo rolling-friction coefficient (m) giving the textbook rolling torque.

    ``C_rr * R`` scaled by ``1 / sqrt(1 - rho^2)`` with ``rho = 5 C_rr / (7 mu)`` (the
    share of MuJoCo's elliptic cone taken by the static friction of a rolling ball),
    ``rho`` capped at 0.9 where the court is too slippery for a ball to roll at all.
    """
    rho = min(5.0 * rolling_resistance / (7.0 * friction), 0.9)
    return rolling_resistance * radius_m / math.sqrt(1.0 - rho * rho)
