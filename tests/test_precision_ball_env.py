"""PrecisionBall-v0: Gymnasium API, seeded determinism, goals, rewards, penalties, bad input."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import neurocoach.world as world
from neurocoach._validate import InputError
from neurocoach.world.precision_ball import scene
from neurocoach.world.precision_ball.env import OBSERVATION_SLICES, PrecisionBallEnv
from neurocoach.world.precision_ball.oracle import PhysicsOracle, _Plan

ALL_IDS = [world.PRECISION_BALL_ID, *world.PRECISION_BALL_STAGE_IDS.values(),
           world.PRECISION_BALL_GAME_ID]


@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value")
@pytest.mark.parametrize("env_id", ALL_IDS)
def test_gymnasium_checker_passes_on_every_registered_id(env_id):
    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_registration_keeps_ring_throw_and_is_idempotent():
    world.register_envs()
    world.register_envs()
    assert "neurocoach/RingThrow-v0" in gymnasium.registry
    for stage, env_id in world.PRECISION_BALL_STAGE_IDS.items():
        assert gymnasium.make(env_id).unwrapped.stage == stage
    env = gymnasium.make(world.PRECISION_BALL_ID, stage=2, ball="bocce", friction=0.4)
    assert (env.unwrapped.stage, env.unwrapped.init_kwargs["ball"]) == (2, "bocce")
    assert env.unwrapped.init_kwargs["friction"] == 0.4


def test_spaces():
    env = PrecisionBallEnv()
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert env.observation_space["observation"].shape == (39,)
    assert env.observation_space["achieved_goal"].shape == (3,)
    assert env.observation_space["desired_goal"].shape == (3,)
    assert env.time_limit_steps == 80


def _rollout(seed, n=40):
    env = PrecisionBallEnv(stage=3)
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for _ in range(n):
        obs, reward, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        out.append((obs, reward, term, trunc, info))
        if term or trunc:
            break
    return out


def _same(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return np.array_equal(np.asarray(a), np.asarray(b))


def test_two_envs_reset_with_one_seed_step_identically():
    a, b, c = _rollout(7), _rollout(7), _rollout(8)
    assert len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    assert not _same(a[0], c[0])


def test_spawns_stay_in_their_documented_regions():
    for stage, jack_region in ((2, scene.JACK_SPAWN_STAGE2), (3, scene.COURT_SPAWN)):
        env = PrecisionBallEnv(stage=stage, n_opponent=4)
        for seed in range(15):
            env.reset(seed=seed)
            pos = env.sim.positions()[:, :2]
            r = env.sim.radii
            assert scene.RED_SPAWN.contains(pos[1])
            assert jack_region.contains(pos[0])
            assert scene.COURT_SPAWN.contains(pos[2:]).all()
            gaps = np.linalg.norm(pos[:, None] - pos[None], axis=-1) - r[:, None] - r[None]
            np.fill_diagonal(gaps, np.inf)
            assert gaps.min() >= 0.02 and gaps[0, 1] >= 0.15
            grip = np.asarray(scene.GRIPPER_START[:2])
            assert np.all(np.linalg.norm(pos - grip, axis=1) >= 0.15 + r)


def test_observation_holds_the_seeds_variables_where_documented():
    env = PrecisionBallEnv(stage=3, n_opponent=2)
    obs, _ = env.reset(seed=3, options={"red_xy": [1.0, 0.7], "jack_xy": [1.5, 0.9],
                                        "blue_xy": [[1.7, 1.0], [1.4, 0.9]]})
    o = obs["observation"]
    pos = env.sim.positions()
    grip = env.sim.grip_position()
    s = OBSERVATION_SLICES
    assert o[s["grip_pos"]] == pytest.approx(grip)
    assert o[s["red_pos"]] == pytest.approx(pos[1])
    assert o[s["red_rel_pos"]] == pytest.approx(pos[1] - grip)
    assert o[s["blue_pos"]] == pytest.approx(pos[3])  # the blue ball closer to the jack
    assert o[s["blue_rel_pos"]] == pytest.approx(pos[3] - grip)
    for key in ("grip_velp", "red_velp", "blue_velp", "red_velr", "blue_velr", "red_rot"):
        assert np.abs(o[s[key]]).max() < 0.01
    assert obs["achieved_goal"] == pytest.approx(pos[1])
    assert obs["desired_goal"] == pytest.approx(pos[0])
    stage1 = PrecisionBallEnv(stage=1)
    obs1, _ = stage1.reset(seed=3)
    assert obs1["achieved_goal"] == pytest.approx(stage1.sim.grip_position())
    assert obs1["desired_goal"] == pytest.approx(stage1.sim.positions()[1])


@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value")
def test_observe_opponents_adds_every_blue_ball_and_changes_nothing_else():
    seen, plain = PrecisionBallEnv(observe_opponents=True), PrecisionBallEnv()
    check_env(seen, skip_render_check=True)
    assert seen.observation_space["opponents"].shape == (6,)
    assert set(seen.observation_space.spaces) - set(plain.observation_space.spaces) == {
        "opponents"}
    a, _ = seen.reset(seed=5)
    b, _ = plain.reset(seed=5)
    for _ in range(4):  # the same episode, observed with one key more
        assert all(np.array_equal(a[k], b[k]) for k in b)
        np.testing.assert_array_equal(a["opponents"].reshape(2, 3),
                                      seen.sim.positions()[seen.sim.blue])
        assert seen.observation_space.contains(a)
        a, *_ = seen.step(np.array([0.3, -0.2, 0.0]))
        b, *_ = plain.step(np.array([0.3, -0.2, 0.0]))
    assert seen.init_kwargs["observe_opponents"] is True
    assert PrecisionBallEnv(**seen.init_kwargs).observe_opponents


def test_thresholds_are_the_seeds_005_m_between_surfaces():
    assert PrecisionBallEnv(stage=3).distance_threshold == pytest.approx(0.05 + 0.11)
    assert PrecisionBallEnv(stage=2, ball="bocce").distance_threshold == pytest.approx(0.13)
    assert PrecisionBallEnv(stage=3, ball="boccia").distance_threshold == pytest.approx(0.185)
    assert PrecisionBallEnv(stage=1).distance_threshold == pytest.approx(0.05 + 0.055)


def _play(env, actions, seed=0, options=None):
    env.reset(seed=seed, options=options)
    steps = []
    for a in actions:
        obs, reward, term, trunc, info = env.step(np.asarray(a, dtype=np.float32))
        steps.append((obs, reward, term, trunc, info))
        if term or trunc:
            break
    return steps


def _check_compute_reward(env, steps):
    achieved = np.array([s[0]["achieved_goal"] for s in steps])
    desired = np.array([s[0]["desired_goal"] for s in steps])
    infos = np.array([s[4] for s in steps], dtype=object)
    rewards = np.array([s[1] for s in steps])
    assert env.compute_reward(achieved, desired, infos) == pytest.approx(rewards)
    for obs, reward, _, _, info in steps:
        assert env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info) == reward


def test_carrying_the_ball_costs_50_per_extra_action_and_compute_reward_agrees():
    """Pushing the ball slowly keeps touching it: every action after the first that
    touches it costs -50; a fast strike (the ball outruns the gripper) is one action."""
    env = PrecisionBallEnv(stage=3, n_opponent=0)
    options = {"red_xy": [0.95, 0.75], "jack_xy": [1.8, 1.1]}
    fast = _play(env, [[1.0, 0.0, 0.0]] * 12, options=options)
    assert max(s[4]["touches"] for s in fast) == 1
    assert all(s[4]["penalty"] == 0.0 for s in fast)
    steps = _play(env, [[0.25, 0.0, 0.0]] * 24, options=options)
    penalties = [s[4]["penalty"] for s in steps]
    touches = [s[4]["touches"] for s in steps]
    assert max(touches) >= 3 and -50.0 in penalties
    for _, reward, _, _, info in steps:
        assert info["repeat_touch"] == (info["penalty"] <= -50)
        assert reward == -1.0 + info["penalty"]
    _check_compute_reward(env, steps)


@pytest.mark.parametrize("ours", [True, False])
def test_touching_the_jack_is_a_foul(ours):
    """v0 pays -50 for a foul; the seed's reward (``our_penalties=False``) pays nothing."""
    env = PrecisionBallEnv(stage=3, n_opponent=0, our_penalties=ours)
    steps = _play(env, [[1.0, 0.0, 0.0]] * 10,
                  options={"red_xy": [1.0, 0.55], "jack_xy": [0.95, 0.75]})
    fouls = [s for s in steps if s[4]["foul_touch"]]
    assert fouls and all(s[4]["penalty"] == (-50.0 if ours else 0.0) for s in fouls)
    assert all(s[4]["touches"] == 0 for s in steps)
    _check_compute_reward(env, steps)


def test_the_seed_s_reward_keeps_the_repeated_touch_penalty():
    env = PrecisionBallEnv(stage=3, n_opponent=0, our_penalties=False)
    steps = _play(env, [[0.25, 0.0, 0.0]] * 24,
                  options={"red_xy": [0.95, 0.75], "jack_xy": [1.8, 1.1]})
    assert any(s[4]["repeat_touch"] for s in steps)
    for _, reward, _, _, info in steps:
        assert info["penalty"] == (-50.0 if info["repeat_touch"] else 0.0)
    with pytest.raises(InputError, match="our_penalties"):
        PrecisionBallEnv(stage=3, our_penalties="no")


@pytest.mark.parametrize("ours", [True, False])
def test_a_ball_off_the_court_ends_the_episode_paying_for_every_step_left(ours):
    """v0 ends the episode and pays -1 per action left; the seed's reward plays on to the
    time limit at -1 per action: both cost what failing to the end costs."""
    env = PrecisionBallEnv(stage=3, n_opponent=0, our_penalties=ours)
    env.reset(seed=0, options={"red_xy": [0.95, 0.95], "jack_xy": [1.8, 0.4]})
    r = env.sim.radii[1]
    plan = _Plan([np.array([0.95, 0.95 - r - 0.0149 - 0.003, 0.4 + r])], np.array([0.0, 1.0, 0.0]))
    steps = []
    while True:
        steps.append(env.step(plan.action(env)))
        if steps[-1][2] or steps[-1][3]:
            break
    out = [i for i, s in enumerate(steps) if s[4]["out_of_court"]]
    assert out and not env.sim.on_court()[1]
    obs, reward, term, trunc, info = steps[out[0]]
    touch_penalty = -50.0 * (int(info["repeat_touch"]) + int(info["foul_touch"]) * ours)
    if ours:
        assert term and not trunc and out[0] == len(steps) - 1
        left = env.time_limit_steps - len(steps)
        assert left > 0
        assert info["penalty"] == pytest.approx(-left + touch_penalty)
    else:
        assert len(steps) == env.time_limit_steps and steps[-1][3] and not steps[-1][2]
        assert info["penalty"] == pytest.approx(touch_penalty)
    assert reward == pytest.approx(-1.0 + info["penalty"])
    assert sum(s[1] for s in steps) <= -env.time_limit_steps
    _check_compute_reward(env, steps)


def test_time_limit_truncates_at_80_actions():
    env = PrecisionBallEnv(stage=2, n_opponent=0)
    steps = _play(env, [[0.0, 0.0, 0.0]] * 100, seed=1)
    assert len(steps) == 80
    assert steps[-1][3] and not steps[-1][2] and not any(s[3] for s in steps[:-1])


def test_success_ends_the_episode_after_two_actions_within_the_threshold():
    env = PrecisionBallEnv(stage=1)
    oracle = PhysicsOracle(env)
    env.reset(seed=4)
    plan = oracle._reach_plan(env)
    steps = []
    while True:
        out = env.step(plan.action(env))
        steps.append(out)
        if out[2] or out[3]:
            break
    flags = [s[4]["is_success"] for s in steps]
    first = flags.index(1.0)
    assert not steps[first][2] and steps[first + 1][2] and first + 2 == len(steps)
    assert steps[first][1] == 0.0 and steps[first + 1][1] == 0.0
    _check_compute_reward(env, steps)


def test_compute_reward_batch_equals_oracle_and_random_step_rewards():
    env = PrecisionBallEnv(stage=2)
    oracle = PhysicsOracle(env, max_rollouts=8)
    env.reset(seed=11)
    angle, scale = oracle._search()
    env.reset(seed=11)
    plan = oracle._strike_plan(env, angle, scale)
    steps = []
    while True:
        steps.append(env.step(plan.action(env)))
        if steps[-1][2] or steps[-1][3]:
            break
    assert steps[-1][4]["is_success"] == 1.0 and steps[-1][2]
    env.action_space.seed(0)
    steps += _play(env, [env.action_space.sample() for _ in range(80)], seed=12)
    assert {s[1] for s in steps} >= {0.0, -1.0}
    _check_compute_reward(env, steps)


def test_modified_reward_needs_the_red_ball_closer_than_the_opponents():
    env = PrecisionBallEnv(stage=3, n_opponent=1, modified_reward=True)
    jack = np.array([1.5, 0.8])
    red_near = jack + [0.11 + 0.03, 0.0]
    blue_nearer = jack + [0.0, 0.11 + 0.01]
    steps = _play(env, [[0, 0, 0]] * 3, options={"red_xy": red_near, "jack_xy": jack,
                                                 "blue_xy": [blue_nearer]})
    assert [s[1] for s in steps] == [-1.0, -1.0, -1.0]
    _check_compute_reward(env, steps)
    plain = PrecisionBallEnv(stage=3, n_opponent=1)
    steps = _play(plain, [[0, 0, 0]] * 3, options={"red_xy": red_near, "jack_xy": jack,
                                                   "blue_xy": [blue_nearer]})
    assert [s[1] for s in steps] == [0.0, 0.0] and steps[-1][2]
    steps = _play(env, [[0, 0, 0]] * 3, options={"red_xy": red_near, "jack_xy": jack,
                                                 "blue_xy": [jack + [0.0, 0.3]]})
    assert [s[1] for s in steps] == [0.0, 0.0] and steps[-1][2]
    _check_compute_reward(env, steps)


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"ball": "petanque"},
         r"^ball must be one of 'default', 'bocce', 'boccia'; got 'petanque'\.$"),
        ({"friction": 0.0}, r"^friction must lie in \(0, 2\]; got 0\.$"),
        ({"friction": 2.01}, r"^friction must lie in \(0, 2\]; got 2\.01\.$"),
        ({"stage": 0}, r"^stage must lie in \[1, 3\]; got 0\.$"),
        ({"stage": 4}, r"^stage must lie in \[1, 3\]; got 4\.$"),
        ({"n_opponent": 5}, r"^n_opponent must lie in \[0, 4\]; got 5\.$"),
        ({"n_opponent": 0, "observe_opponents": True},
         r"^observe_opponents needs opponent balls; got n_opponent=0 \(set"),
    ],
)
def test_bad_constructor_input_raises_one_line_input_error(kwargs, pattern):
    with pytest.raises(InputError, match=pattern) as err:
        gymnasium.make(world.PRECISION_BALL_ID, **kwargs)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "action",
    [[np.nan, 0.0, 0.0], [0.0, np.inf, 0.0], [1.5, 0.0, 0.0], [0.0, 0.0, -1.01], [0.1, 0.2]],
)
def test_bad_actions_raise_input_error_naming_value_and_range(action):
    env = PrecisionBallEnv()
    env.reset(seed=0)
    pattern = r"^action must be 3 finite numbers in \[-1, 1\]; got "
    with pytest.raises(InputError, match=pattern) as err:
        env.step(np.asarray(action))
    message = str(err.value)
    assert "\n" not in message and str(action[0]) in message


def test_step_before_reset_and_bad_options_are_refused():
    pattern = r"^render_mode must be one of None, 'rgb_array'; got 'human'\.$"
    with pytest.raises(InputError, match=pattern):
        PrecisionBallEnv(render_mode="human")
    env = PrecisionBallEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(3))
    with pytest.raises(InputError, match=r"options\['red_xy'\]"):
        env.reset(options={"red_xy": [np.nan, 0.7]})
    with pytest.raises(InputError, match=r"modified_reward needs stage 2 or 3"):
        PrecisionBallEnv(stage=1, modified_reward=True)


@pytest.mark.filterwarnings("ignore:.*Box observation space (minimum|maximum) value")
@pytest.mark.parametrize("stage", [2, 3])
def test_near_ball_starts_put_the_gripper_beside_the_ball_in_their_fraction(stage):
    """Issue 23 item 4.2: ``near_ball_start=p`` starts a fraction p of the episodes with
    the grip site at the red ball's centre height, 0.07-0.12 m beyond its surface, inside
    the reach, every other ball clear of it, the gripper still; ``0`` leaves v0's
    episodes as they were."""
    env = PrecisionBallEnv(stage=stage, near_ball_start=1.0)
    check_env(env, skip_render_check=True)
    start = np.asarray(scene.GRIPPER_START)
    radii, red = env.sim.radii, env._active_red
    # v0's own start drifts in its first still action (FetchSlide's mocap follows the
    # gripper's body, about 5 mm): a near-ball start may drift no more than that
    v0 = PrecisionBallEnv(stage=stage)
    first = v0.reset(seed=0)[0]["observation"][OBSERVATION_SLICES["grip_pos"]]
    drift = np.linalg.norm(v0.step(np.zeros(3, np.float32))[0]["observation"][
        OBSERVATION_SLICES["grip_pos"]] - first)
    for seed in range(8):
        obs, _ = env.reset(seed=seed)
        grip = obs["observation"][OBSERVATION_SLICES["grip_pos"]]
        pos = env.sim.positions()
        gap = np.linalg.norm(grip[:2] - pos[red, :2]) - radii[red]
        assert 0.068 <= gap <= 0.122, gap
        assert abs(grip[2] - pos[red, 2]) < 0.005 and scene.REACH.contains(grip[:2])
        assert np.linalg.norm(grip - start) > 0.02  # it moved from the usual start
        others = [i for i in range(len(radii)) if i != red]
        clear = np.linalg.norm(pos[others, :2] - grip[:2], axis=1) - radii[others]
        assert clear.min() >= 0.14, clear  # the jack and blue balls: 0.15 m from its target
        obs, _, _, _, info = env.step(np.zeros(3, np.float32))
        assert info["touches"] == 0 and info["penalty"] == 0.0
        moved = obs["observation"][OBSERVATION_SLICES["grip_pos"]] - grip
        assert np.linalg.norm(moved) <= drift + 1e-3, (moved, drift)  # none left over
        assert np.abs(obs["observation"][OBSERVATION_SLICES["red_velp"]]).max() < 1e-3
    half = PrecisionBallEnv(stage=stage, near_ball_start=0.5)
    near = [np.linalg.norm(half.reset(seed=s)[0]["observation"][0:3] - start) > 0.02
            for s in range(40)]
    assert 10 <= sum(near) <= 30
    # v0's episode at seed 3, as the code before near-ball starts drew it (558e674)
    obs, _ = PrecisionBallEnv(stage=3, near_ball_start=0.0).reset(seed=3)
    np.testing.assert_allclose(obs["observation"][OBSERVATION_SLICES["red_pos"]][:2],
                               [0.958564916714, 0.644724202638], atol=1e-9)
    np.testing.assert_allclose(obs["desired_goal"][:2], [1.640757248467, 0.807697645245],
                               atol=1e-9)
    np.testing.assert_allclose(obs["observation"][0:3], start, atol=2e-3)
    with pytest.raises(InputError, match="near_ball_start"):
        PrecisionBallEnv(stage=3, near_ball_start=1.5)
