"""UCB1 and Thompson sampling: regret on a known Bernoulli bandit, clean and through a channel."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.learn.bandits import UCB1, ThompsonSampling
from neurocoach.learn.noisy_rewards import (
    NoisyChannelPosterior,
    RawReward,
    SurrogateReward,
    decode_outcomes,
)

THETA = np.array([0.3, 0.45, 0.5, 0.7, 0.4])


def regret(learner, n_trials, seed, channel=(0.0, 0.0)):
    """Pseudo-regret max(theta) - theta[chosen] of each trial, mean over rows, (n_trials,)."""
    rng = np.random.default_rng(seed)
    rows = np.arange(learner.n_states)
    out = np.empty(n_trials)
    for t in range(n_trials):
        a = learner.select(rows, rng)
        out[t] = np.mean(THETA.max() - THETA[a])
        truth = rng.random(len(rows)) < THETA[a]
        learner.update(rows, a, decode_outcomes(truth, rng.random(len(rows)), *channel), rng)
    return out


@pytest.mark.parametrize("make", [lambda: UCB1(200, 5), lambda: ThompsonSampling(200, 5)])
def test_regret_grows_like_log_t_not_t(make):
    per_trial = regret(make(), 1000, seed=1)
    uniform = THETA.max() - THETA.mean()  # a random player's regret per trial
    assert per_trial.sum() < 0.5 * uniform * 1000
    # sublinear: the last 200 trials cost under half the first 200 (for log t growth the
    # share is ln 1.25 / ln 200 = 0.04 in the limit; UCB1's constants keep it higher at
    # this horizon), and under a quarter of a random player's
    assert per_trial[800:].sum() < 0.5 * per_trial[:200].sum()
    assert per_trial[800:].mean() < 0.25 * uniform


def test_thompson_beats_ucb1_on_bernoulli_arms():
    # Chapelle & Li (2011) and Kaufmann et al. (2012): Thompson's constants are smaller
    assert regret(ThompsonSampling(200, 5), 600, seed=2).sum() < regret(
        UCB1(200, 5), 600, seed=2).sum()


def test_ucb1_tries_every_arm_before_repeating_one():
    learner = UCB1(3, 5)
    rng = np.random.default_rng(3)
    seen = np.zeros((3, 5), int)
    for _ in range(5):
        a = learner.select(np.arange(3), rng)
        seen[np.arange(3), a] += 1
        learner.update(np.arange(3), a, np.ones(3, bool), rng)
    assert np.all(seen == 1)


@pytest.mark.parametrize("model", [SurrogateReward(0.2, 0.2), NoisyChannelPosterior(0.2, 0.2)])
def test_noise_aware_thompson_still_finds_the_best_arm_through_a_noisy_channel(model):
    learner = ThompsonSampling(200, 5, reward=model)
    regret(learner, 800, seed=4, channel=(0.2, 0.2))
    plan = learner.plan(np.random.default_rng(0))
    assert np.mean(plan == 3) > 0.8
    est = learner.estimates()[:, 3]
    assert abs(est.mean() - 0.7) < 0.05  # the corrected estimate, not the decoded 0.62
    raw = ThompsonSampling(200, 5, reward=RawReward())
    regret(raw, 800, seed=4, channel=(0.2, 0.2))
    assert abs(raw.estimates()[:, 3].mean() - (0.7 * 0.8 + 0.3 * 0.2)) < 0.05


def test_bad_input_is_refused():
    with pytest.raises(InputError, match="c must"):
        UCB1(2, 3, c=-1)
    with pytest.raises(InputError, match="reward must be a RewardModel"):
        ThompsonSampling(2, 3, reward="posterior")
    with pytest.raises(InputError, match="n_actions"):
        UCB1(2, 1)
