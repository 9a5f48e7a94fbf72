"""The learners' throws as physics: commands, execution noise, success tables, the oracle."""

import numpy as np
import pytest

from neurocoach.experiments.seed000 import study as loop
from neurocoach.learn.oracle import physics_oracle
from neurocoach.learn.throw_actions import (
    ROBOT_NOISE,
    JunctionCells,
    JunctionEvaluator,
    JunctionTrialWorld,
    ThrowGrid,
    calibration_quantiser,
    command_throws,
    perform,
    state_distance_m,
    success_rates,
)
from neurocoach.people.throwers import enact
from neurocoach.robot.imitation import ROBOT_ARM
from neurocoach.world.ring_throw import RingConfiguration, simulate_throws


def test_the_robot_arm_is_the_closed_loops():
    assert ROBOT_ARM is loop.ROBOT_ARM


@pytest.mark.parametrize("along, left", [(0.0, 0.0), (0.06, 0.0), (0.0, -0.03)])
def test_a_noiseless_grid_throw_lands_at_its_aim_point(along, left):
    states = np.array([0, 35])
    q, qdot = command_throws(state_distance_m(states), np.radians(40.0), along, left)
    pan = np.radians([-10.0, 25.0])
    position, velocity = perform(q, qdot, pan, np.zeros((2, 10)), ROBOT_NOISE)
    box = RingConfiguration(state_distance_m(states), np.zeros(2), pan)
    out = simulate_throws(position, velocity, box)
    assert out.miss_radial_m == pytest.approx(np.hypot(along, left), abs=1e-3)


def test_perform_is_enacts_noise_model_with_given_normals():
    q, qdot = command_throws(state_distance_m([5, 20]), np.radians([30.0, 55.0]), 0.0, 0.0)
    draws = np.random.default_rng(1)  # enact draws the joint noise, then the velocity noise
    z = np.concatenate([draws.standard_normal((2, 5)), draws.standard_normal((2, 5))], axis=1)
    position, velocity = perform(q, qdot, np.zeros(2), z, ROBOT_NOISE)
    ref = enact(q, qdot, ROBOT_ARM, rng=np.random.default_rng(1))
    np.testing.assert_allclose(ref.release_position_m, position)
    np.testing.assert_allclose(ref.release_velocity_mps, velocity)
    still, _ = perform(q, qdot, np.zeros(2), np.zeros((2, 10)), ROBOT_NOISE)
    assert not np.allclose(still, position)


def test_a_commands_success_rate_does_not_depend_on_what_is_measured_with_it():
    grid = ThrowGrid()
    p = grid.parameters(np.array([80, 100]))
    q, qdot = command_throws(state_distance_m([3, 30]), p[:, 0], p[:, 1], p[:, 2])
    together = success_rates(q, qdot, [3, 30], [80, 100], 60, ROBOT_NOISE, 0, 2)
    alone = success_rates(q[1:], qdot[1:], [30], [100], 60, ROBOT_NOISE, 0, 2)
    assert together[1] == alone[0]


def test_aim_errors_cost_success_and_the_oracle_is_at_least_the_best_grid_throw():
    grid = ThrowGrid()
    states = np.array([27])  # 7 ft, no tilt
    actions = np.arange(grid.n_actions)
    p = grid.parameters(actions)
    q, qdot = command_throws(state_distance_m(np.full(len(actions), 27)), p[:, 0], p[:, 1],
                             p[:, 2])
    rates = success_rates(q, qdot, np.full(len(actions), 27), actions, 40, ROBOT_NOISE, 0, 2)
    centred = (p[:, 1] == 0) & (p[:, 2] == 0)
    far = np.abs(p[:, 1]) >= 0.09
    assert rates[centred].mean() > 0.8 > 0.1 > rates[far].mean()
    best = int(np.argmax(rates))
    result = physics_oracle(0, 3, states=states, start=p[best:best + 1], n_search=60,
                            n_measure=300)
    assert result.success[0] >= rates[best] - 0.1  # measured on fresh throws; 40 vs 300 draws
    assert result.success[0] > 0.85


def test_junction_cells_are_thrown_as_their_centres_with_keyed_outcomes():
    quantiser = calibration_quantiser(0, 6, n_experts=3, throws_per_expert=30)
    assert quantiser.n_actions == 2**18
    cells = JunctionCells(quantiser)
    world = JunctionTrialWorld(cells, ROBOT_NOISE, 0, 7, runs=(4,))
    rows, acts, t = np.array([0, 20]), np.array([5, 2**17 + 9]), np.array([0, 3])
    first = world.outcomes(rows, acts, t)
    again = world.outcomes(rows[::-1], acts[::-1], t[::-1])
    np.testing.assert_array_equal(first[1], again[1][::-1])
    np.testing.assert_array_equal(first[0], again[0][::-1])
    q, qdot = cells.commands([20], [2**17 + 9])
    cells.clear_cache()
    q2, qdot2 = cells.commands([20], [2**17 + 9])
    np.testing.assert_array_equal(q, q2)
    np.testing.assert_array_equal(qdot, qdot2)
    rate = JunctionEvaluator(cells, 20, 0, 8)(np.array([20]), np.array([2**17 + 9]))
    assert 0.0 <= rate[0] <= 1.0
