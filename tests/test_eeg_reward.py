"""The EEG-reward wrapper decodes outcomes at the requested confusion and pays them."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from neurocoach._validate import InputError
from neurocoach.bci.eeg_reward import DecodedOutcomeReward, decoded_step_rewards
from neurocoach.world.precision_ball.env import PrecisionBallEnv


class _Outcomes(gym.Env):
    """Steps alternate success and failure (success on odd steps); penalty -50 every 7th."""

    observation_space = spaces.Box(-1.0, 1.0, (1,))
    action_space = spaces.Box(-1.0, 1.0, (1,))

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.t = 0
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action):
        self.t += 1
        ok = self.t % 2 == 1
        penalty = -50.0 if self.t % 7 == 0 else 0.0
        info = {"is_success": float(ok), "penalty": penalty}
        return np.zeros(1, dtype=np.float32), (0.0 if ok else -1.0) + penalty, False, False, info


def _collect(env, n):
    env.reset(seed=0)
    rows = []
    for _ in range(n):
        _, r, _, _, info = env.step(np.zeros(1))
        rows.append((info["true_success"], info["decoded_success"], r, info["penalty"]))
    return np.array(rows, dtype=float)


@pytest.mark.parametrize("false_alarm, miss", [(0.2, 0.1), (0.05, 0.3)])
def test_decoded_outcomes_have_the_requested_confusion(false_alarm, miss):
    env = DecodedOutcomeReward(_Outcomes(), false_alarm, miss, seed=1)
    rows = _collect(env, 40_000)
    true, dec = rows[:, 0].astype(bool), rows[:, 1].astype(bool)
    fa = np.mean(~dec[true])
    ms = np.mean(dec[~true])
    n = true.sum()
    assert abs(fa - false_alarm) < 4 * np.sqrt(false_alarm * (1 - false_alarm) / n)
    assert abs(ms - miss) < 4 * np.sqrt(miss * (1 - miss) / (~true).sum())


def test_raw_pays_the_decoded_bit_and_keeps_the_penalty():
    env = DecodedOutcomeReward(_Outcomes(), 0.2, 0.1, reward_model="raw", seed=2)
    rows = _collect(env, 2_000)
    expected = np.where(rows[:, 1] == 1, 0.0, -1.0) + rows[:, 3]
    assert np.array_equal(rows[:, 2], expected)
    no_pen = _collect(DecodedOutcomeReward(_Outcomes(), 0.2, 0.1, keep_penalty=False, seed=2),
                      2_000)
    assert set(np.unique(no_pen[:, 2])) <= {0.0, -1.0}


def test_surrogate_reward_is_unbiased_for_the_true_reward():
    env = DecodedOutcomeReward(_Outcomes(), 0.25, 0.15, reward_model="surrogate",
                               keep_penalty=False, seed=3)
    rows = _collect(env, 60_000)
    true = rows[:, 0].astype(bool)
    # E[r_hat | true success] = 0 and E[r_hat | true failure] = -1 (the -1/0 scale)
    spread = 1.0 / (1 - 0.25 - 0.15)
    se = spread / np.sqrt(true.sum())
    assert abs(rows[true, 2].mean() - 0.0) < 5 * se
    assert abs(rows[~true, 2].mean() + 1.0) < 5 * se
    raw = _collect(DecodedOutcomeReward(_Outcomes(), 0.25, 0.15, keep_penalty=False, seed=3),
                   60_000)
    assert raw[true, 2].mean() < -0.2  # the raw reward is biased: false alarms cost


def test_a_perfect_decoder_reproduces_the_env_reward_on_precision_ball():
    env = DecodedOutcomeReward(PrecisionBallEnv(stage=1), 0.0, 0.0, seed=0)
    env.reset(seed=4)
    rng = np.random.default_rng(0)
    for _ in range(40):
        _, r, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        assert r == info["true_reward"]
        if term or trunc:
            break


def test_bad_rates_and_models_are_refused():
    with pytest.raises(InputError, match="false_alarm"):
        DecodedOutcomeReward(_Outcomes(), 1.2, 0.1)
    with pytest.raises(InputError, match="below 1"):
        DecodedOutcomeReward(_Outcomes(), 0.6, 0.5)
    with pytest.raises(InputError, match="reward_model"):
        DecodedOutcomeReward(_Outcomes(), 0.1, 0.1, reward_model="posterior")
    with pytest.raises(InputError, match="reward_model"):
        decoded_step_rewards([True], 0.1, 0.1, "nope")
