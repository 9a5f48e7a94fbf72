"""PrecisionBall scene: Fetch from the installed package, the court, the balls, the reach."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from neurocoach.world.assets import fetch_assets_dir
from neurocoach.world.precision_ball import physics as phys
from neurocoach.world.precision_ball import scene
from neurocoach.world.precision_ball.sim import PrecisionBallSim


def test_scene_includes_fetch_from_the_installed_package_not_a_copy():
    xml = scene.scene_xml(scene.SceneConfig())
    fetch = fetch_assets_dir()
    assert f'file="{fetch / "robot.xml"}"' in xml and f'file="{fetch / "shared.xml"}"' in xml
    assert f'meshdir="{fetch.parent / "stls" / "fetch"}"' in xml
    repo = Path(__file__).resolve().parents[1]
    assert not list(repo.glob("src/**/*.stl")) and not list(repo.glob("src/**/robot.xml"))


@pytest.mark.parametrize("ball", ["default", "bocce", "boccia"])
def test_compiled_balls_and_court_pairs_carry_the_seeds_values(ball):
    config = scene.SceneConfig(ball=ball, friction=0.7, n_red=2, n_blue=3)
    model = scene.build_model(config)
    spec = phys.BALL_SETS[ball]
    for name, _, want in config.balls:
        geom = model.geom(name)
        assert model.body(name).mass[0] == pytest.approx(want.mass_kg)
        assert geom.size[0] == pytest.approx(want.radius_m)
    assert model.body("jack").mass[0] == pytest.approx(spec.jack.mass_kg)
    court = model.geom("court").id
    assert model.npair == len(config.balls)
    for p in range(model.npair):
        assert model.pair_geom1[p] == court and model.pair_dim[p] == 6
        radius = model.geom_size[model.pair_geom2[p], 0]
        assert model.pair_friction[p, :2] == pytest.approx([0.7, 0.7])
        assert model.pair_friction[p, 3] == pytest.approx(
            phys.mujoco_rolling_coefficient(phys.ROLLING_RESISTANCE, radius, 0.7))
    assert model.opt.cone == int(mujoco.mjtCone.mjCONE_ELLIPTIC)
    assert model.opt.timestep == phys.SIM_TIMESTEP_S


def test_court_is_fetchslides_table():
    assert scene.COURT_X == pytest.approx((0.69941906, 1.94941906))
    assert scene.COURT_Y == pytest.approx((0.30018422, 1.20018422))
    model = scene.build_model(scene.SceneConfig())
    assert model.geom("court").size == pytest.approx([0.625, 0.45, 0.2])
    for region in (scene.RED_SPAWN, scene.REACH, scene.COURT_SPAWN):
        corners = np.array([[x, y] for x in region.x for y in region.y])
        assert np.all((corners[:, 0] > scene.COURT_X[0]) & (corners[:, 0] < scene.COURT_X[1]))
        assert np.all((corners[:, 1] > scene.COURT_Y[0]) & (corners[:, 1] < scene.COURT_Y[1]))
    red = np.array([[x, y] for x in scene.RED_SPAWN.x for y in scene.RED_SPAWN.y])
    assert scene.REACH.contains(red).all()


def _drive_to(sim: PrecisionBallSim, target: np.ndarray, steps: int = 30) -> float:
    sim.reset()
    for _ in range(steps):
        sim.act(np.clip(target - sim.grip_position(), -0.05, 0.05))
    return float(np.linalg.norm(sim.grip_position() - target))


def test_gripper_starts_where_documented_and_reaches_the_reach_region():
    sim = PrecisionBallSim(scene.SceneConfig(n_red=1, n_blue=0))
    sim.reset()
    assert sim.grip_position() == pytest.approx(scene.GRIPPER_START, abs=0.002)
    z = scene.COURT_TOP_Z + phys.BALL_SETS["default"].player.radius_m
    for x in scene.REACH.x:
        for y in scene.REACH.y:
            assert _drive_to(sim, np.array([x, y, z])) < 0.01
    # Pointing down, the arm is straight short of x = 1.3: the reach is what it says.
    assert _drive_to(sim, np.array([1.35, 0.75, z])) > 0.02


def test_fingers_stay_closed_while_the_gripper_moves():
    sim = PrecisionBallSim(scene.SceneConfig(n_red=1, n_blue=0))
    sim.reset()
    m = sim.model
    fingers = [m.jnt_qposadr[m.joint(f"robot0:{s}_gripper_finger_joint").id] for s in "rl"]
    for k in range(20):
        sim.act(np.array([0.05 * np.cos(k), 0.05 * np.sin(k), 0.02]))
        assert np.abs(sim.data.qpos[fingers]).max() < 1e-3
