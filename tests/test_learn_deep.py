"""Deep baselines: the one-step bandit env through the checkers, SB3 agents on the same trials."""

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from gymnasium.utils.env_checker import check_env as gymnasium_check_env  # noqa: E402
from stable_baselines3.common.env_checker import check_env  # noqa: E402

from neurocoach._validate import InputError  # noqa: E402
from neurocoach.learn.compare import (  # noqa: E402
    LearnerSpec,
    TableEvaluator,
    TableWorld,
    run_learners,
)
from neurocoach.learn.deep_bandit import (  # noqa: E402
    ThrowBanditEnv,
    action_index,
    box_to_levels,
    state_features,
)
from neurocoach.learn.deep_sb3 import SB3BanditLearner  # noqa: E402
from neurocoach.learn.noisy_rewards import NoisyChannelPosterior, SurrogateReward  # noqa: E402
from neurocoach.learn.throw_actions import ThrowGrid  # noqa: E402
from neurocoach.world.ring_throw import N_STATES, state_index  # noqa: E402

DIMS = (2, 3, 2)  # a small grid: 12 throws


@pytest.mark.parametrize("action", ["multidiscrete", "discrete", "box"])
@pytest.mark.parametrize("observation", ["features", "onehot"])
def test_bandit_env_passes_the_sb3_and_gymnasium_checkers(action, observation):
    env = ThrowBanditEnv(ThrowGrid().dims, action=action, observation=observation)
    check_env(env, warn=True)
    gymnasium_check_env(ThrowBanditEnv(ThrowGrid().dims, action=action, observation=observation),
                        skip_render_check=True)


def test_an_episode_is_one_throw_of_the_fixed_state_with_its_success_probability():
    p = np.zeros((N_STATES, 12))
    p[7, 5] = 1.0
    env = ThrowBanditEnv(DIMS, action="discrete", state=7, success_probability=p)
    obs, info = env.reset(seed=0)
    assert info["state"] == 7
    np.testing.assert_array_equal(obs, state_features([7])[0])
    _, reward, terminated, truncated, info = env.step(5)
    assert (reward, terminated, truncated, info["action_index"]) == (1.0, True, False, 5)
    env.reset()
    assert env.step(4)[1] == 0.0


def test_state_features_name_each_states_bins():
    f = state_features(np.arange(N_STATES))
    assert f.shape == (N_STATES, 3) and f.min() == -1 and f.max() == 1
    assert len({tuple(r) for r in f}) == N_STATES
    np.testing.assert_allclose(state_features([int(state_index(2, 0, 1))])[0], [1 / 3, -1, 0])


def test_box_actions_snap_to_the_nearest_level_and_index_as_the_grid_numbers_throws():
    np.testing.assert_array_equal(box_to_levels([[-1, 0.0, 0.9], [0.2, -0.4, -0.1]], (6, 7, 5)),
                                  [[0, 3, 4], [3, 2, 2]])
    grid = ThrowGrid()
    levels = np.array([[5, 6, 4], [0, 0, 0], [2, 3, 1]])
    index = action_index(levels, "multidiscrete", grid.dims)
    params = grid.parameters(index)
    np.testing.assert_allclose(np.degrees(params[:, 0]),
                               np.asarray(grid.elevation_deg)[levels[:, 0]])
    np.testing.assert_allclose(params[:, 1], np.asarray(grid.along_m)[levels[:, 1]])
    np.testing.assert_allclose(params[:, 2], np.asarray(grid.left_m)[levels[:, 2]])
    box = 2.0 * levels / (np.asarray(grid.dims) - 1) - 1.0
    np.testing.assert_array_equal(action_index(box, "box", grid.dims), index)
    with pytest.raises(InputError, match="multidiscrete"):
        action_index([[6, 0, 0]], "multidiscrete", grid.dims)


class SpyChannel:
    """The perfect binary channel, recording every decoded throw."""

    name, accuracy, false_alarm, miss, drops_trials = "spy", 1.0, 0.0, 0.0, False

    def __init__(self):
        self.calls = []

    def decode(self, success, error_draw):
        self.calls.append((np.asarray(success).copy(), np.asarray(error_draw).copy()))
        return np.asarray(success, bool), np.ones(len(success), bool)


def easy_table(n_actions=12, best=7):
    """Every state's best throw is ``best`` (always in); the others go in 10 % of the time."""
    p = np.full((N_STATES, n_actions), 0.1)
    p[:, best] = 1.0
    return p


def deep_spec(algorithm, **kwargs):
    return LearnerSpec(algorithm, lambda n, r: SB3BanditLearner(n, algorithm, DIMS, r, **kwargs),
                       family="deep")


def test_a_deep_learner_gets_exactly_its_budget_of_the_worlds_trials():
    p = easy_table()
    world = TableWorld(p, 3, 4, max_trials=20, runs=(0, 1))
    channel = SpyChannel()
    (record,) = run_learners([(deep_spec("a2c"), channel, 0)], world, TableEvaluator(p), batch=0,
                             budgets=[4, 6], rng_seed=3, learner_kind=5, winning=p == 1.0)
    n_trials = sum(len(c[0]) for c in channel.calls)
    assert n_trials == 6 * world.n_rows
    assert set(record.planned_success) == {4, 6}
    assert record.planned_success[6].shape == (2, N_STATES)
    assert record.winning_share.shape == (2, 6) and np.all((0 <= record.winning_share)
                                                         & (record.winning_share <= 1))


def test_the_plan_at_a_budget_does_not_depend_on_later_budgets():
    p = easy_table()
    world = TableWorld(p, 3, 4, max_trials=20, runs=(0,))

    def plans(budgets):
        (record,) = run_learners([(deep_spec("ppo"), 1.0, 0)], world, TableEvaluator(p), batch=0,
                                 budgets=budgets, rng_seed=3, learner_kind=5)
        return record.planned_success

    np.testing.assert_array_equal(plans([3])[3], plans([3, 5])[3])


def test_deep_runs_are_reproducible_from_the_seed():
    p = np.random.default_rng(1).random((N_STATES, 12))
    world = TableWorld(p, 3, 4, max_trials=10, runs=(0,))
    out = [run_learners([(deep_spec("dqn"), 0.8, 1)], world, TableEvaluator(p), batch=0,
                        budgets=[8], rng_seed=5, learner_kind=5)[0].planned_success[8]
           for _ in range(2)]
    np.testing.assert_array_equal(out[0], out[1])


@pytest.mark.parametrize("algorithm", ["a2c", "dqn"])
def test_a_deep_learner_finds_the_throw_that_always_goes_in(algorithm):
    p = easy_table()
    world = TableWorld(p, 2, 4, max_trials=40, runs=(0,))
    (record,) = run_learners([(deep_spec(algorithm), 1.0, 0)], world, TableEvaluator(p), batch=0,
                             budgets=[40], rng_seed=2, learner_kind=5)
    # a random plan scores 0.175; the best throw 1
    assert record.planned_success[40].mean() > 0.8


def test_rewards_a_network_cannot_use_and_channels_that_drop_trials_are_refused():
    with pytest.raises(InputError, match="posterior"):
        SB3BanditLearner(36, "ppo", DIMS, NoisyChannelPosterior(0.1, 0.1))
    with pytest.raises(InputError, match="algorithm"):
        SB3BanditLearner(36, "rainbow", DIMS)
    with pytest.raises(InputError, match="multiple"):
        SB3BanditLearner(40, "ppo", DIMS)
    assert SB3BanditLearner(36, "sac", DIMS, SurrogateReward(0.1, 0.1)).reward.name == "surrogate"

    class Dropping(SpyChannel):
        drops_trials = True

    world = TableWorld(easy_table(), 3, 4, max_trials=5, runs=(0,))
    with pytest.raises(InputError, match="cannot leave a trial out"):
        run_learners([(deep_spec("a2c"), Dropping(), 0)], world, TableEvaluator(easy_table()),
                     batch=0, budgets=[2], rng_seed=0, learner_kind=5)


def test_an_untrained_sac_plans_the_box_centre_no_aim_offset():
    """The prior the README warns about: before any update SAC's plan is the grid's centre."""
    dims = ThrowGrid().dims
    p = np.full((N_STATES, int(np.prod(dims))), 0.5)
    world = TableWorld(p, 3, 4, max_trials=2, runs=(0,))
    spec = LearnerSpec("sac", lambda n, r: SB3BanditLearner(n, "sac", dims, r), family="deep")
    plans = {}

    def evaluator(rows, actions):
        plans["x"] = np.asarray(actions)
        return np.zeros(len(rows))

    run_learners([(spec, 1.0, 0)], world, evaluator, batch=0, budgets=[1], rng_seed=0,
                 learner_kind=5)  # 36 throws: below SAC's learning_starts, no update yet
    levels = (plans["x"][:, None] // np.array([35, 5, 1])) % np.array(dims)
    centre = (levels[:, 1] == 3) & (levels[:, 2] == 2) & np.isin(levels[:, 0], (2, 3))
    assert centre.mean() >= 0.8  # offsets 0 m / 0 m at 40 or 50 deg in nearly every state
