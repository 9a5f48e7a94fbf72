"""The PrecisionBall scene: Fetch from gymnasium-robotics, a court, a jack and balls (MJCF).

The scene is built the way FetchSlide is (seed 002 modified FetchSlide): an MJCF file
that ``<include>``s gymnasium-robotics' own ``shared.xml`` (materials, meshes, the
mocap weld) and ``robot.xml`` (the 7-DoF Fetch) by absolute path, with ``meshdir``
and ``texturedir`` pointing into the installed package, so no asset is copied. Our
part adds FetchSlide's floor and light, the court, the balls, two joint equalities
that hold the gripper fingers closed (FetchSlide's ``block_gripper``), and explicit
ball-court contact pairs that carry the court friction and rolling resistance.

Geometry (metres, world frame of FetchSlide: x away from the robot, z up)
-------------------------------------------------------------------------
* Court: FetchSlide's table, 1.25 x 0.90, top at z = 0.40, x in [0.699, 1.949],
  y in [0.300, 1.200]; wood-coloured (the seed's default court is wood) so the white
  jack shows.
* Robot: FetchSlide's base placement (``slide0 = 0.05``, ``slide1 = 0.48``); the
  gripper starts, every episode, with its grip site at :data:`GRIPPER_START`
  (0.75, 0.75, 0.46), pointing down: 6 cm above the court, the centre height of the
  0.11-0.135 m balls, 0.20 m or more from any red ball.
* Reach: with the gripper pointing down (FetchSlide's fixed orientation, which the
  weld enforces), the grip site reaches every point of :data:`REACH` (x in
  [0.75, 1.15], y in [0.40, 1.10]) at ball-centre height within 1 cm; beyond
  x = 1.2 the arm is straight and falls short (measured by driving the mocap there;
  ``tests/test_precision_ball_scene.py``).
* Red ball spawn (:data:`RED_SPAWN`): x in [0.95, 1.05], y in [0.55, 0.95], inside the
  reach with room for the gripper on every side of the ball.
* Stage-2 jack (:data:`JACK_SPAWN_STAGE2`): the reach region; stage-3 jack and the
  opponent's balls (:data:`COURT_SPAWN`): the court less 0.10 m at each edge.
* Out of play balls wait on the floor beside the court (:func:`parking_position`).

Contacts: balls collide with each other, the robot and the floor through MuJoCo's
collision filter (``contype=4, conaffinity=5``); the court (``contype=2,
conaffinity=1``) meets the robot through the filter and each ball only through its
explicit ``<pair>`` (``condim=6``: sliding, spin and rolling friction), elliptic cones,
``impratio`` 10 (see :mod:`neurocoach.world.precision_ball.physics`). One contact
sensor per ball (``touch:<ball>``, in ball order) counts the robot's contacts with it.
"""

from __future__ import annotations

import copy
import functools
import logging
from dataclasses import dataclass

import mujoco
import numpy as np

from neurocoach.world.assets import fetch_assets_dir
from neurocoach.world.precision_ball.physics import (
    BALL_BALL_FRICTION,
    DEFAULT_BALL,
    DEFAULT_FRICTION,
    FRICTION_IMPEDANCE_RATIO,
    ROLLING_RESISTANCE,
    SIM_TIMESTEP_S,
    BallSpec,
    check_ball,
    check_friction,
    check_rolling_resistance,
    mujoco_rolling_coefficient,
)

logger = logging.getLogger(__name__)

__all__ = [
    "COURT_CENTER_XY",
    "COURT_HALF_SIZE_XY",
    "COURT_SPAWN",
    "COURT_TOP_Z",
    "COURT_X",
    "COURT_Y",
    "FETCH_INITIAL_SLIDES",
    "GRIPPER_QUAT",
    "GRIPPER_START",
    "JACK_SPAWN_STAGE2",
    "REACH",
    "RED_SPAWN",
    "Region",
    "SceneConfig",
    "build_model",
    "parking_position",
    "scene_xml",
]


@dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle on the court (m).

    Parameters
    ----------
    x : tuple of float
        ``(x_min, x_max)``.
    y : tuple of float
        ``(y_min, y_max)``.
    """

    x: tuple[float, float]
    y: tuple[float, float]

    def contains(self, xy: np.ndarray) -> np.ndarray:
        """Whether each point of ``xy`` (..., 2) lies in the rectangle."""
        xy = np.asarray(xy, dtype=float)
        return ((xy[..., 0] >= self.x[0]) & (xy[..., 0] <= self.x[1])
                & (xy[..., 1] >= self.y[0]) & (xy[..., 1] <= self.y[1]))

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One uniform point (2,) of the rectangle."""
        return np.array([rng.uniform(*self.x), rng.uniform(*self.y)])

    def toward(self, other: Region, fraction: float) -> Region:
        """The rectangle whose bounds lie ``fraction`` of the way to ``other``'s: itself
        at 0, exactly ``other`` at 1."""
        f = float(fraction)

        def mix(a: tuple[float, float], b: tuple[float, float]) -> tuple[float, float]:
            return ((1.0 - f) * a[0] + f * b[0], (1.0 - f) * a[1] + f * b[1])

        return Region(x=mix(self.x, other.x), y=mix(self.y, other.y))


#: Centre of the court's top (m): FetchSlide's ``table0`` body.
COURT_CENTER_XY = (1.32441906, 0.75018422)
#: Half length and half width of the court (m): FetchSlide's ``table0`` geom.
COURT_HALF_SIZE_XY = (0.625, 0.45)
#: Height of the court's surface (m): FetchSlide's table top.
COURT_TOP_Z = 0.4
#: Court extent along x (m).
COURT_X = (COURT_CENTER_XY[0] - COURT_HALF_SIZE_XY[0], COURT_CENTER_XY[0] + COURT_HALF_SIZE_XY[0])
#: Court extent along y (m).
COURT_Y = (COURT_CENTER_XY[1] - COURT_HALF_SIZE_XY[1], COURT_CENTER_XY[1] + COURT_HALF_SIZE_XY[1])
#: Where the grip site starts each episode (m).
GRIPPER_START = (0.75, 0.75, 0.46)
#: Gripper orientation (w, x, y, z), FetchSlide's fixed ``rot_ctrl``: pointing down.
GRIPPER_QUAT = (0.7071067811865476, 0.0, 0.7071067811865476, 0.0)
#: FetchSlide's base placement: the robot's three base slide joints (m).
FETCH_INITIAL_SLIDES = {"robot0:slide0": 0.05, "robot0:slide1": 0.48, "robot0:slide2": 0.0}
#: What the grip site can reach at ball-centre height (m).
REACH = Region(x=(0.75, 1.15), y=(0.40, 1.10))
#: Where the robot's red ball in play appears (m).
RED_SPAWN = Region(x=(0.95, 1.05), y=(0.55, 0.95))
#: Where the stage-2 jack appears: within reach (m).
JACK_SPAWN_STAGE2 = REACH
#: Where the stage-3 jack and the opponent's balls appear: the court less 0.10 m.
COURT_SPAWN = Region(x=(COURT_X[0] + 0.10, COURT_X[1] - 0.10),
                     y=(COURT_Y[0] + 0.10, COURT_Y[1] - 0.10))

#: Ball colours (RGBA): white jack, red robot balls, blue opponent balls.
_RGBA = {"jack": "0.95 0.95 0.9 1", "red": "0.85 0.1 0.1 1", "blue": "0.1 0.25 0.85 1"}


@dataclass(frozen=True)
class SceneConfig:
    """What a scene is built from.

    Parameters
    ----------
    ball : str
        Ball set name (``"default"``, ``"bocce"``, ``"boccia"``).
    friction : float
        Court sliding friction, (0, 2].
    rolling_resistance : float
        Court rolling resistance C_rr, (0, 0.2].
    n_red, n_blue : int
        Robot's and opponent's balls in the model, 0-4 (at least one red).
    sleep : bool
        Let MuJoCo put bodies at rest to sleep (they wake on contact); it only saves
        time.
    """

    ball: str = DEFAULT_BALL
    friction: float = DEFAULT_FRICTION
    rolling_resistance: float = ROLLING_RESISTANCE
    n_red: int = 1
    n_blue: int = 2
    sleep: bool = True

    def __post_init__(self) -> None:
        check_ball(self.ball)
        check_friction(self.friction)
        check_rolling_resistance(self.rolling_resistance)

    @property
    def balls(self) -> tuple[tuple[str, str, BallSpec], ...]:
        """``(name, colour, spec)`` of every ball: jack, red0.., blue0.. in that order."""
        bs = check_ball(self.ball)
        out = [("jack", "jack", bs.jack)]
        out += [(f"red{i}", "red", bs.player) for i in range(self.n_red)]
        out += [(f"blue{i}", "blue", bs.player) for i in range(self.n_blue)]
        return tuple(out)


def parking_position(colour: str, index: int, radius: float) -> np.ndarray:
    """Where an out-of-play ball rests: on the floor, 0.25 m beside the court (m, (3,))."""
    x = COURT_X[0] + 0.15 + 0.16 * index
    y = {"red": COURT_Y[1] + 0.25, "blue": COURT_Y[0] - 0.25, "jack": COURT_Y[1] + 0.5}[colour]
    return np.array([x, y, radius])


#: The robot's base stands on the floor, held by FetchSlide's stiff base slides; its
#: mesh-floor contacts only cost time, so they are excluded.
_ROBOT_FLOOR_EXCLUDES = "".join(
    f'<exclude body1="world" body2="robot0:{b}"/>'
    for b in ("base_link", "estop_link", "laser_link", "torso_fixed_link")
)


def _ball_xml(name: str, colour: str, spec: BallSpec, pos: np.ndarray) -> str:
    return (
        f'<body name="{name}" pos="{pos[0]:.10g} {pos[1]:.10g} {pos[2]:.10g}">'
        f'<freejoint name="{name}:joint"/>'
        f'<geom name="{name}" type="sphere" size="{spec.radius_m:.10g}" '
        f'mass="{spec.mass_kg:.10g}" condim="3" contype="4" conaffinity="5" '
        f'friction="{BALL_BALL_FRICTION} 0.005 0.0001" rgba="{_RGBA[colour]}"/>'
        "</body>"
    )


def scene_xml(config: SceneConfig) -> str:
    """The scene's MJCF text (absolute include paths into gymnasium-robotics)."""
    fetch = fetch_assets_dir()
    assets = fetch.parent
    bodies, pairs, sensors = [], [], []
    counts: dict[str, int] = {}
    for name, colour, spec in config.balls:
        k = counts.get(colour, 0)
        counts[colour] = k + 1
        bodies.append(_ball_xml(name, colour, spec, parking_position(colour, k, spec.radius_m)))
        mu_r = mujoco_rolling_coefficient(config.rolling_resistance, spec.radius_m,
                                          config.friction)
        mu = config.friction
        sensors.append(f'<contact name="touch:{name}" subtree1="robot0:base_link" '
                       f'geom2="{name}" data="found"/>')
        pairs.append(
            f'<pair geom1="court" geom2="{name}" condim="6" '
            f'friction="{mu:.10g} {mu:.10g} {mu_r:.10g} {mu_r:.10g} {mu_r:.10g}"/>'
        )
    sleep = ' sleep="enable"' if config.sleep else ""
    cx, cy = COURT_CENTER_XY
    hx, hy = COURT_HALF_SIZE_XY
    return f"""<mujoco model="precision_ball">
  <compiler angle="radian" meshdir="{assets / 'stls' / 'fetch'}"
            texturedir="{assets / 'textures'}"/>
  <option timestep="{SIM_TIMESTEP_S}" cone="elliptic" impratio="{FRICTION_IMPEDANCE_RATIO:g}">
    <flag warmstart="enable"{sleep}/>
  </option>
  <visual><global offwidth="1280" offheight="960"/></visual>
  <include file="{fetch / 'shared.xml'}"/>
  <worldbody>
    <geom name="floor0" pos="1 0.75 0" size="1.05 0.7 1" type="plane" condim="3"
          material="floor_mat"/>
    <include file="{fetch / 'robot.xml'}"/>
    <body name="court" pos="{cx} {cy} {COURT_TOP_Z / 2}">
      <geom name="court" size="{hx} {hy} {COURT_TOP_Z / 2}" type="box" condim="3"
            contype="2" conaffinity="1" rgba="0.72 0.56 0.38 1" mass="2000"
            friction="{config.friction:.6g} 0.005 0.0001"/>
    </body>
    {''.join(bodies)}
    <light directional="true" ambient="0.2 0.2 0.2" diffuse="0.8 0.8 0.8" specular="0.3 0.3 0.3"
           castshadow="false" pos="0 0 4" dir="0 0 -1" name="light0"/>
  </worldbody>
  <equality>
    <joint name="hold_r_finger" joint1="robot0:r_gripper_finger_joint" polycoef="0 0 0 0 0"/>
    <joint name="hold_l_finger" joint1="robot0:l_gripper_finger_joint" polycoef="0 0 0 0 0"/>
  </equality>
  <contact>
    {''.join(pairs)}
    {_ROBOT_FLOOR_EXCLUDES}
  </contact>
  <sensor>{''.join(sensors)}</sensor>
</mujoco>"""


@functools.lru_cache(maxsize=32)
def _compiled(config: SceneConfig) -> mujoco.MjModel:
    model = mujoco.MjModel.from_xml_string(scene_xml(config))
    # gymnasium-robotics' reset_mocap_welds: the weld holds the gripper at the mocap
    # body itself (identity relative pose), not at the compile-time offset.
    for i in range(model.neq):
        if model.eq_type[i] == int(mujoco.mjtEq.mjEQ_WELD):
            model.eq_data[i, :7] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    logger.debug("compiled PrecisionBall scene %s", config)
    return model


def build_model(config: SceneConfig) -> mujoco.MjModel:
    """Compile the scene of ``config`` (cached) and return a private copy."""
    return copy.copy(_compiled(config))
