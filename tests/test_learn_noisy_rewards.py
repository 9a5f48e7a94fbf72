"""Noise-aware rewards against independent facts: Monte Carlo means, closed-form posteriors."""

import numpy as np
import pytest
from scipy import special, stats

from neurocoach._validate import InputError
from neurocoach.learn.noisy_rewards import (
    NoisyChannelPosterior,
    RawReward,
    SurrogateReward,
    channel_rates,
    check_observed,
    decode_outcomes,
    make_reward_model,
    noisy_channel_posterior_moments,
    surrogate_rewards,
)


@pytest.mark.parametrize("e_plus, e_minus", [(0.1, 0.1), (0.3, 0.05), (0.05, 0.35)])
@pytest.mark.parametrize("theta", [0.0, 0.2, 0.85, 1.0])
def test_surrogate_reward_is_unbiased_by_monte_carlo(e_plus, e_minus, theta):
    rng = np.random.default_rng(1)
    n = 400_000
    truth = rng.random(n) < theta
    decoded = decode_outcomes(truth, rng.random(n), e_plus, e_minus)
    reward = SurrogateReward(e_plus, e_minus).rewards(decoded)
    se = reward.std() / np.sqrt(n)
    assert abs(reward.mean() - theta) < 5 * se + 1e-12
    # the raw decoded bit is biased whenever the channel errs
    if 0 < theta < 1:
        assert abs(decoded.mean() - theta) > 5 * se


def test_surrogate_values_are_wang_et_al_equation_one():
    low, high = surrogate_rewards(0.1, 0.2)  # e+ = 0.1, e- = 0.2, D = 0.7
    assert low == pytest.approx(-0.2 / 0.7)
    assert high == pytest.approx(0.8 / 0.7)
    assert surrogate_rewards(0.0, 0.0) == (0.0, 1.0)


def test_channel_has_the_asked_error_rates_and_balanced_accuracy():
    rng = np.random.default_rng(2)
    n = 200_000
    truth = rng.random(n) < 0.4
    decoded = decode_outcomes(truth, rng.random(n), 0.15, 0.05)
    false_alarm = np.mean(~decoded[truth])
    miss = np.mean(decoded[~truth])
    assert false_alarm == pytest.approx(0.15, abs=0.005)
    assert miss == pytest.approx(0.05, abs=0.003)
    e_plus, e_minus = channel_rates(0.8)
    assert 1 - (e_plus + e_minus) / 2 == pytest.approx(0.8)


def test_a_better_channel_errs_on_a_subset_of_a_worse_ones_throws():
    rng = np.random.default_rng(3)
    truth = rng.random(5000) < 0.5
    u = rng.random(5000)
    good = decode_outcomes(truth, u, *channel_rates(0.9)) != truth
    bad = decode_outcomes(truth, u, *channel_rates(0.7)) != truth
    assert good.sum() > 0
    assert np.all(bad[good])


@pytest.mark.parametrize("n, k", [(0, 0), (1, 1), (7, 3), (40, 38), (200, 1)])
def test_posterior_with_a_perfect_channel_is_the_beta_binomial_posterior(n, k):
    mean, var = noisy_channel_posterior_moments(np.array([n]), np.array([k]), 0.0, 0.0)
    a, b = 1 + k, 1 + n - k
    assert mean[0] == pytest.approx(a / (a + b), abs=2e-4)
    assert var[0] == pytest.approx(a * b / ((a + b) ** 2 * (a + b + 1)), rel=0.02, abs=1e-6)


def exact_mixture_moments(n, k, e_plus, e_minus, a0=1.0, b0=1.0):
    """The posterior as a mixture over the latent number of true successes (by convolution)."""
    rho = (1 - e_plus) / ((1 - e_plus) + e_minus)  # P(true success | decoded success) kernel
    sigma = e_plus / (e_plus + 1 - e_minus)  # P(true success | decoded failure) kernel
    c = np.convolve(stats.binom.pmf(np.arange(k + 1), k, rho),
                    stats.binom.pmf(np.arange(n - k + 1), n - k, sigma))
    m = np.arange(n + 1)
    logw = np.log(np.maximum(c, 1e-300)) + special.betaln(a0 + m, b0 + n - m)
    w = np.exp(logw - logw.max())
    w /= w.sum()
    total = a0 + b0 + n
    mean = np.sum(w * (a0 + m) / total)
    second = np.sum(w * (a0 + m) * (a0 + m + 1) / (total * (total + 1)))
    return mean, second - mean**2


@pytest.mark.parametrize("n, k", [(5, 4), (20, 6), (60, 50)])
@pytest.mark.parametrize("e_plus, e_minus", [(0.1, 0.1), (0.25, 0.05)])
def test_posterior_matches_the_exact_latent_count_mixture(n, k, e_plus, e_minus):
    mean, var = noisy_channel_posterior_moments(np.array([n]), np.array([k]), e_plus, e_minus)
    ref_mean, ref_var = exact_mixture_moments(n, k, e_plus, e_minus)
    assert mean[0] == pytest.approx(ref_mean, abs=2e-4)
    assert var[0] == pytest.approx(ref_var, rel=0.02)


def test_posterior_concentrates_on_the_true_rate_not_the_decoded_one():
    rng = np.random.default_rng(4)
    theta, n = 0.75, 500
    truth = rng.random(n) < theta
    decoded = decode_outcomes(truth, rng.random(n), 0.2, 0.2)
    model = NoisyChannelPosterior(0.2, 0.2)
    mean = model.mean(np.array([n]), np.array([decoded.sum()]))[0]
    sd = model.std(np.array([n]), np.array([decoded.sum()]))[0]
    assert abs(mean - theta) < 3 * sd
    assert abs(decoded.mean() - theta) > 3 * sd  # the decoded rate is pulled toward 0.5


def test_posterior_draws_have_the_posterior_moments():
    model = NoisyChannelPosterior(0.1, 0.15)
    n, k = np.full(100_000, 30), np.full(100_000, 21)
    draws = model.sample(n, k, np.random.default_rng(5))
    assert draws.mean() == pytest.approx(model.mean(n[:1], k[:1])[0], abs=2e-3)
    assert draws.std() == pytest.approx(model.std(n[:1], k[:1])[0], rel=0.02)
    assert draws.min() >= 0 and draws.max() <= 1


def test_raw_model_is_the_beta_posterior_of_the_decoded_bits():
    model = RawReward()
    assert model.mean(np.array([10]), np.array([7]))[0] == pytest.approx(8 / 12)
    assert list(model.rewards(np.array([True, False]))) == [1.0, 0.0]


def test_bad_input_names_the_parameter():
    with pytest.raises(InputError, match="false_alarm \\+ miss"):
        SurrogateReward(0.6, 0.5)
    with pytest.raises(InputError, match="reward"):
        make_reward_model("bayes")
    with pytest.raises(InputError, match="balanced_accuracy"):
        channel_rates(0.4)
    with pytest.raises(InputError, match="NaN"):
        check_observed(np.array([1.0, np.nan]), 2)
    with pytest.raises(InputError, match="0/1"):
        check_observed(np.array([1.0, 0.5]), 2)
    with pytest.raises(InputError, match="shape"):
        check_observed(np.array([True]), 2)
    with pytest.raises(InputError, match="k <= n"):
        RawReward().mean(np.array([3]), np.array([4]))


def test_posterior_moments_do_not_depend_on_what_else_is_asked():
    # a pair's moments are the same bits alone or in a batch with others, so runs that
    # share the cache in another order (parallel workers, resumes) agree exactly
    from neurocoach.learn.noisy_rewards import _PosteriorTable

    rng = np.random.default_rng(3)
    n = rng.integers(1, 400, 900)
    k = (rng.random(900) * (n + 1)).astype(int)
    batch = _PosteriorTable(0.1, 0.2, 1.0, 1.0).lookup(n, k)
    for i in rng.choice(900, 25, replace=False):
        alone = _PosteriorTable(0.1, 0.2, 1.0, 1.0).lookup(n[i:i + 1], k[i:i + 1])
        assert alone[0][0] == batch[0][i] and alone[1][0] == batch[1][i]
