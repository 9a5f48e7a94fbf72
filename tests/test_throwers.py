"""Tests of the simulated throwers (neurocoach.people.throwers)."""

import dataclasses

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.people.arm import HumanArm
from neurocoach.people.throwers import (
    ExpertThrower,
    Throw,
    Trainee,
    aim_release_velocity,
    enact,
    make_expert_panel,
)
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    N_STATES,
    RingConfiguration,
    draw_configurations,
    simulate_throws,
)

STATES = np.arange(N_STATES)


def _outcome(throw, config, geometry=DEFAULT_GEOMETRY):
    return simulate_throws(throw.release_position_m, throw.release_velocity_mps, config, geometry)


@pytest.fixture(scope="module")
def panel_results():
    """10 experts x 36 states x 50 throws, as in the paper's training phase."""
    panel = make_expert_panel(10, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    states = np.repeat(STATES, 50)
    success = []
    for expert in panel:
        config = draw_configurations(states, rng)
        success.append(_outcome(expert.throw(config, rng), config).success)
    return states, np.array(success)


def test_aimed_velocity_hits_the_centre_with_drag():
    rng = np.random.default_rng(3)
    config = draw_configurations(np.repeat(STATES, 3), rng)
    n = len(config)
    position = np.column_stack([rng.uniform(0.2, 0.7, n), rng.uniform(-0.3, 0.0, n),
                                rng.uniform(0.9, 1.4, n)])
    elevation = rng.uniform(np.radians(10), np.radians(60), n)
    velocity = aim_release_velocity(position, config, DEFAULT_GEOMETRY, elevation)
    out = simulate_throws(position, velocity, config)
    assert out.miss_radial_m.max() < 1e-4
    speed = np.linalg.norm(velocity, axis=1)
    np.testing.assert_allclose(np.arcsin(velocity[:, 2] / speed), elevation)


def test_aim_offset_moves_the_landing_point():
    config = RingConfiguration([1.5], [0.0], [0.0])
    out = simulate_throws(
        [[0.4, -0.1, 1.1]],
        aim_release_velocity([[0.4, -0.1, 1.1]], config, DEFAULT_GEOMETRY, 0.6,
                             target_offset_m=[0.05, 0.02]),
        config,
    )
    np.testing.assert_allclose(out.crossing_point_m[0, :2], [1.55, 0.02], atol=1e-4)


def test_unreachable_elevation_raises():
    config = RingConfiguration([1.5], [0.0], [0.0])
    with pytest.raises(InputError, match="launch_elevation_rad"):
        aim_release_velocity([[0.4, 0.0, 0.5]], config, DEFAULT_GEOMETRY, -0.5)


@pytest.mark.parametrize("elevation_deg", [25.0, 55.0])
def test_noiseless_expert_hits_the_centre_in_all_36_states(elevation_deg):
    expert = ExpertThrower(joint_noise_rad=0.0, velocity_noise_fraction=0.0,
                           elevation_range_deg=(elevation_deg, elevation_deg))
    config = draw_configurations(STATES, np.random.default_rng(4))
    throw = expert.throw(config, np.random.default_rng(5))
    out = _outcome(throw, config)
    assert out.miss_radial_m.max() < 0.01
    assert throw.action_vector.shape == (N_STATES, 18)
    # the trunk faces the box and the palm velocity is what the joints produce
    np.testing.assert_allclose(throw.q[:, 0], config.pan_rad)
    np.testing.assert_allclose(expert.arm.release(throw.q, throw.qdot)[1],
                               throw.release_velocity_mps)


def test_expert_panel_success_rate_matches_the_paper(panel_results):
    # seed 000, III.A: (58 +- 6) % of the experts' throws were errors
    states, success = panel_results
    assert 0.36 <= success.mean() <= 0.48


def test_expert_success_falls_with_distance(panel_results):
    states, success = panel_results
    by_distance = [success[:, states // 9 == i].mean() for i in range(4)]
    assert by_distance[0] > by_distance[3]
    assert all(a > b for a, b in zip(by_distance, by_distance[1:]))


def test_experts_are_comparable_but_not_identical(panel_results):
    _, success = panel_results
    per_expert = success.mean(axis=1)
    assert 0.0 < per_expert.std() < 0.1


def test_panel_differs_in_skill_and_style():
    panel = make_expert_panel(10, np.random.default_rng(0))
    assert len({e.joint_noise_rad for e in panel}) == 10
    assert len({e.elevation_range_deg for e in panel}) == 10
    assert make_expert_panel(3, np.random.default_rng(9)) == make_expert_panel(
        3, np.random.default_rng(9))


def test_launch_elevation_changes_success():
    # style matters: within one expert, higher lobs beat flat throws at a steep tilt
    rng = np.random.default_rng(6)
    states = np.repeat(STATES[STATES % 9 >= 6], 40)  # tilt in [20, 30) deg
    config = draw_configurations(states, rng)
    low = ExpertThrower(elevation_range_deg=(15.0, 20.0)).throw(config, rng)
    high = ExpertThrower(elevation_range_deg=(50.0, 55.0)).throw(config, rng)
    assert _outcome(high, config).success.mean() > _outcome(low, config).success.mean() + 0.05


def test_enact_without_noise_reproduces_the_throw():
    expert = ExpertThrower()
    config = draw_configurations(STATES, np.random.default_rng(7))
    throw = expert.throw(config, np.random.default_rng(8))
    again = enact(throw.q, throw.qdot, expert.arm, 0.0, 0.0)
    for field in dataclasses.fields(Throw):
        np.testing.assert_array_equal(getattr(again, field.name), getattr(throw, field.name))


def test_robot_enacts_more_precisely_than_an_expert():
    expert = ExpertThrower()
    config = draw_configurations(np.repeat(STATES, 20), np.random.default_rng(10))
    plan = expert.intended_throw(config, np.radians(40.0))
    rng = np.random.default_rng(11)
    robot = _outcome(enact(plan.q, plan.qdot, expert.arm, rng=rng), config)
    person = _outcome(enact(plan.q, plan.qdot, expert.arm, expert.joint_noise_rad,
                            expert.velocity_noise_fraction, rng), config)
    assert np.median(robot.miss_radial_m) < 0.5 * np.median(person.miss_radial_m)
    with pytest.raises(InputError, match="rng"):
        enact(plan.q, plan.qdot, expert.arm)


def test_trainee_noise_falls_with_sessions():
    child = Trainee()
    noise = np.array([child.imitation_noise(s) for s in range(36)])
    assert np.all(np.diff(noise, axis=0) < 0)
    assert noise[0] == pytest.approx((child.initial_joint_noise_rad,
                                      child.initial_velocity_noise_fraction))
    excess = noise[-1, 0] - child.floor_joint_noise_rad
    assert 0 < excess < 0.02 * (child.initial_joint_noise_rad - child.floor_joint_noise_rad)


def test_trainee_improves_and_prefers_a_consistent_demonstrator():
    expert = ExpertThrower()
    states = np.repeat(STATES, 20)
    config = draw_configurations(states, np.random.default_rng(12))
    plan = expert.intended_throw(config, np.radians(40.0))
    varied = expert.throw(config, np.random.default_rng(13))  # a human's varying demos
    child = Trainee(arm=HumanArm(expert.height_m))
    rng = np.random.default_rng(14)

    def within_6in(throw):
        return _outcome(throw, config).within(0.1524).mean()

    first = within_6in(child.imitate(plan.q, plan.qdot, 0, rng))
    last = within_6in(child.imitate(plan.q, plan.qdot, 35, rng))
    from_varied = within_6in(child.imitate(varied.q, varied.qdot, 35, rng))
    assert last > first + 0.2
    assert last > from_varied
