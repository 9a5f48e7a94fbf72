"""PrecisionBall physics: the seed's balls, bad input, rolling resistance against the textbook."""

import math

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.world.precision_ball import physics as phys
from neurocoach.world.precision_ball.scene import SceneConfig
from neurocoach.world.precision_ball.sim import PrecisionBallSim


def test_ball_sets_are_the_seeds():
    default, bocce, boccia = (phys.BALL_SETS[k] for k in ("default", "bocce", "boccia"))
    assert (default.player.mass_kg, default.player.diameter_m) == (0.920, 0.110)
    assert (default.jack.mass_kg, default.jack.diameter_m) == (0.275, 0.110)
    assert bocce.player == default.player and bocce.jack.diameter_m == 0.050
    # The pallino has the 920 g ball's density.
    density = bocce.player.mass_kg / bocce.player.diameter_m**3
    assert bocce.jack.mass_kg / bocce.jack.diameter_m**3 == pytest.approx(density)
    assert boccia.player == boccia.jack == phys.BallSpec(0.275, 0.135)
    assert phys.COURT_FRICTIONS == (0.1, 0.4, 0.7, 1.0) and phys.DEFAULT_FRICTION == 0.1


def test_seed_timing_constants():
    assert phys.SUBSTEPS_PER_ACTION * phys.SIM_TIMESTEP_S == pytest.approx(0.05)
    assert phys.TIME_LIMIT_STEPS * phys.ACTION_PERIOD_S == pytest.approx(4.0)
    assert phys.HOLD_ACTIONS * phys.SUBSTEPS_PER_ACTION == phys.HOLD_SIM_STEPS == 50


@pytest.mark.parametrize(
    ("call", "pattern"),
    [
        (lambda: phys.check_ball("petanque"),
         r"^ball must be one of 'default', 'bocce', 'boccia'; got 'petanque'\.$"),
        (lambda: phys.check_friction(0.0), r"^friction must lie in \(0, 2\]; got 0\.$"),
        (lambda: phys.check_friction(2.5), r"^friction must lie in \(0, 2\]; got 2\.5\.$"),
        (lambda: phys.check_friction(float("nan")), r"^friction must be finite; got nan\.$"),
        (lambda: phys.check_stage(0), r"^stage must lie in \[1, 3\]; got 0\.$"),
        (lambda: phys.check_stage(4), r"^stage must lie in \[1, 3\]; got 4\.$"),
        (lambda: phys.check_rolling_resistance(0.3),
         r"^rolling_resistance must lie in \(0, 0\.2\]; got 0\.3\.$"),
    ],
)
def test_bad_physical_input_names_value_and_range(call, pattern):
    with pytest.raises(InputError, match=pattern) as err:
        call()
    assert "\n" not in str(err.value)


def test_textbook_formulas_are_consistent():
    c_rr, mu, v = 0.04, 0.4, 0.8
    a = phys.rolling_deceleration(c_rr)
    assert a == pytest.approx(5 / 7 * c_rr * 9.81)
    assert phys.rolling_stop_distance(v, c_rr) == pytest.approx(7 * v**2 / (10 * c_rr * 9.81))
    # Skid until rolling at 5/7 v: distance from the kinematics of the two phases.
    t_skid = 2 * v / (7 * mu * 9.81)
    skid = v * t_skid - 0.5 * mu * 9.81 * t_skid**2
    expected = skid + phys.rolling_stop_distance(5 / 7 * v, c_rr)
    assert phys.struck_stop_distance(v, mu, c_rr) == pytest.approx(expected)
    s = phys.struck_stop_distance(v, mu, c_rr)
    assert phys.launch_speed_for_distance(s, mu, c_rr) == pytest.approx(v)


def test_rolling_coefficient_compensates_the_elliptic_cone():
    r = 0.055
    assert phys.mujoco_rolling_coefficient(0.04, r, 1.0) == pytest.approx(
        0.04 * r / math.sqrt(1 - (5 * 0.04 / 7) ** 2))
    # The cap keeps slippery courts finite.
    assert phys.mujoco_rolling_coefficient(0.2, r, 0.01) == pytest.approx(
        0.2 * r / math.sqrt(1 - 0.81))


def _stop_distance(sim: PrecisionBallSim, ball: int, speed: float, rolling: bool) -> float:
    start = np.array([0.95, 0.75])
    sim.reset()
    sim.launch_ball(ball, start, np.array([speed, 0.0]), rolling=rolling)
    sim.wake()
    for _ in range(200):
        sim.advance(phys.SUBSTEPS_PER_ACTION)
        if np.linalg.norm(sim.linear_velocities()[ball]) < 1e-3:
            break
    assert sim.on_court()[ball]
    return float(sim.positions()[ball, 0] - start[0])


@pytest.mark.parametrize("friction", phys.COURT_FRICTIONS)
@pytest.mark.parametrize("ball", ["default", "bocce", "boccia"])
def test_stopping_distance_matches_the_textbook(friction, ball):
    """A ball launched rolling, and one struck sliding without spin, stop within 5 %
    of the textbook distance at every court friction of the seed."""
    sim = PrecisionBallSim(SceneConfig(ball=ball, friction=friction, n_red=1, n_blue=0))
    c_rr = phys.ROLLING_RESISTANCE
    for jack_or_red, speed in ((1, 0.45), (0, 0.35)):
        rolled = _stop_distance(sim, jack_or_red, speed, rolling=True)
        assert rolled == pytest.approx(phys.rolling_stop_distance(speed, c_rr), rel=0.05)
    struck = _stop_distance(sim, 1, 0.6, rolling=False)
    assert struck == pytest.approx(phys.struck_stop_distance(0.6, friction, c_rr), rel=0.05)


def test_rolling_resistance_is_what_stops_the_ball():
    """Rolling resistance, not sliding friction, stops a rolling ball: doubling C_rr
    halves the distance, and a five times higher court friction changes it little."""
    def rolled(friction, c_rr):
        sim = PrecisionBallSim(SceneConfig(friction=friction, rolling_resistance=c_rr,
                                           n_red=1, n_blue=0))
        return _stop_distance(sim, 1, 0.4, rolling=True)

    base = rolled(0.2, 0.04)
    assert rolled(0.2, 0.08) == pytest.approx(base / 2, rel=0.05)
    assert rolled(1.0, 0.04) == pytest.approx(base, rel=0.05)
