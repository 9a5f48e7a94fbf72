"""Decoded brain feedback as a noisy binary channel, and rewards that correct for it.

The channel
-----------
A throw's true outcome is a success (``1``) or a failure (``0``). The BCI reports it
through an error detector (seed 000: an ErrP means "failure"), which makes two kinds of
mistake, named as in Wang, Liu & Li (2020):

``false_alarm`` (``e+``)
    ``P(decoded failure | true success)``: an ErrP detected after a good throw.
``miss`` (``e-``)
    ``P(decoded success | true failure)``: no ErrP detected after a bad throw.

Balanced accuracy is ``1 - (e+ + e-) / 2``; :func:`channel_rates` turns a balanced
accuracy into symmetric rates ``e+ = e- = 1 - accuracy``. Sensitivity and specificity of
an ErrP detector cross-validated in the offline phase map onto the channel as
``e- = 1 - sensitivity`` (errors missed) and ``e+ = 1 - specificity`` (correct throws
flagged); seed 000 reports 0.89 and 0.97 (Table IV), a balanced accuracy of 0.93.

Reward models (what a learner is told after each decoded outcome)
-----------------------------------------------------------------
Every model offers a per-trial scalar :meth:`~RewardModel.rewards` (for learners that
update on each reward: automata, Q-learning) and, from an arm's counts of trials ``n``
and decoded successes ``k``, an estimate of its true success probability
:meth:`~RewardModel.mean`, a spread :meth:`~RewardModel.std` and posterior-style
:meth:`~RewardModel.sample` draws (for estimator learners: pursuit, UCB, Thompson).

``"raw"`` (:class:`RawReward`)
    The decoded bit as the reward, as seed 000 does; estimates assume a perfect channel
    (the Beta(1, 1) posterior of the decoded successes).
``"surrogate"`` (:class:`SurrogateReward`)
    The unbiased surrogate reward of Wang, Liu & Li (2020), "Reinforcement Learning with
    Perturbed Rewards", AAAI, eq. (1) for binary rewards ``r- = 0``, ``r+ = 1``::

        r_hat(decoded success) = ((1 - e-) r+ - e+ r-) / (1 - e+ - e-) = (1 - e-) / D
        r_hat(decoded failure) = ((1 - e+) r- - e- r+) / (1 - e+ - e-) = -e- / D

    with ``D = 1 - e+ - e-``; its expectation over the channel is the true reward. The
    mean of an arm's surrogate rewards is ``(k / n - e-) / D``, which can leave [0, 1].
``"posterior"`` (:class:`NoisyChannelPosterior`)
    A Beta(a0, b0) prior on each arm's true success probability ``theta``, observed
    through the known channel: ``P(decoded success | theta) = e- + D theta``. The
    posterior is not Beta; it is the mixture over the latent number ``m`` of true
    successes, ``sum_m w_m Beta(a0 + m, b0 + n - m)``. We evaluate it on a grid of
    ``theta`` (midpoint rule, 2048 cells) and keep its mean and variance for every
    ``(n, k)`` once asked for; :meth:`~NoisyChannelPosterior.sample` draws from the Beta
    with the same mean and variance (exact when the channel is perfect). The per-trial
    reward it gives is the arm's posterior mean after the observation.

The models need the channel's rates, which in practice come from the decoder's
cross-validation; in :mod:`neurocoach.learn.compare` they are the simulated channel's
own rates.
"""

from __future__ import annotations

import functools
import logging

import numpy as np

from neurocoach._validate import InputError, check_float, check_fraction, check_option

logger = logging.getLogger(__name__)

__all__ = [
    "REWARD_MODELS",
    "channel_rates",
    "decode_outcomes",
    "surrogate_rewards",
    "noisy_channel_posterior_moments",
    "RewardModel",
    "RawReward",
    "SurrogateReward",
    "NoisyChannelPosterior",
    "make_reward_model",
    "check_observed",
]

REWARD_MODELS = ("raw", "surrogate", "posterior")
_GRID_CELLS = 2048


def channel_rates(balanced_accuracy: float) -> tuple[float, float]:
    """Return symmetric ``(false_alarm, miss)`` rates of a given balanced accuracy.

    Parameters
    ----------
    balanced_accuracy : float
        In [0.5, 1]: ``1 - (e+ + e-) / 2``.

    Returns
    -------
    tuple of float
        ``(e+, e-)``, both ``1 - balanced_accuracy``.
    """
    acc = check_float("balanced_accuracy", balanced_accuracy, min_value=0.5, max_value=1.0)
    return 1.0 - acc, 1.0 - acc


def _check_rates(false_alarm: float, miss: float) -> tuple[float, float]:
    e_plus = check_fraction("false_alarm", false_alarm)
    e_minus = check_fraction("miss", miss)
    if e_plus + e_minus >= 1.0:
        raise InputError(
            "false_alarm + miss must be below 1 (a decoder better than chance); got "
            f"{e_plus:g} + {e_minus:g} = {e_plus + e_minus:g}."
        )
    return e_plus, e_minus


def decode_outcomes(success, error_draw, false_alarm: float, miss: float) -> np.ndarray:
    """Pass true outcomes through the binary channel.

    Parameters
    ----------
    success : array-like of bool, shape (n,)
        True outcomes.
    error_draw : array-like of float, shape (n,)
        Uniform draws in [0, 1), one per outcome; outcome ``i`` is flipped when
        ``error_draw[i]`` is below its flip rate (``e+`` for a success, ``e-`` for a
        failure). Feeding the same draws to several channels couples them: a channel's
        errors are a subset of every worse channel's.
    false_alarm, miss : float
        ``e+`` and ``e-`` in [0, 1].

    Returns
    -------
    ndarray of bool, shape (n,)
        The decoded outcomes.
    """
    e_plus = check_fraction("false_alarm", false_alarm)
    e_minus = check_fraction("miss", miss)
    success = np.asarray(success, dtype=bool)
    u = np.asarray(error_draw, dtype=float)
    if u.shape != success.shape:
        raise InputError(
            f"error_draw must have the shape of success {success.shape}; got {u.shape}."
        )
    flip = u < np.where(success, e_plus, e_minus)
    return success ^ flip


def surrogate_rewards(false_alarm: float, miss: float) -> tuple[float, float]:
    """Return Wang et al.'s surrogate ``(r_hat(decoded failure), r_hat(decoded success))``.

    For binary rewards ``r- = 0`` and ``r+ = 1``; see the module docstring.
    """
    e_plus, e_minus = _check_rates(false_alarm, miss)
    d = 1.0 - e_plus - e_minus
    return -e_minus / d, (1.0 - e_minus) / d


def _as_counts(n, k) -> tuple[np.ndarray, np.ndarray]:
    n = np.asarray(n)
    k = np.asarray(k)
    if n.shape != k.shape:
        raise InputError(f"n and k must have one shape; got {n.shape} and {k.shape}.")
    if np.any(n < 0) or np.any(k < 0) or np.any(k > n):
        raise InputError("counts must satisfy 0 <= k <= n.")
    return n.astype(np.int64), k.astype(np.int64)


class _PosteriorTable:
    """Posterior mean and variance of theta per (n, k), computed on first use and kept."""

    def __init__(self, e_plus: float, e_minus: float, a0: float, b0: float) -> None:
        self.theta = (np.arange(_GRID_CELLS) + 0.5) / _GRID_CELLS
        self.log_prior = (a0 - 1.0) * np.log(self.theta) + (b0 - 1.0) * np.log1p(-self.theta)
        q = e_minus + (1.0 - e_plus - e_minus) * self.theta
        self.log_q, self.log_not_q = np.log(q), np.log1p(-q)
        self.mean = np.full((0, 0), np.nan)
        self.var = np.full((0, 0), np.nan)

    def _grow(self, size: int) -> None:
        cap = max(64, self.mean.shape[0])
        while cap <= size:
            cap *= 2
        if cap > self.mean.shape[0]:
            for name in ("mean", "var"):
                old = getattr(self, name)
                new = np.full((cap, cap), np.nan)
                new[: old.shape[0], : old.shape[1]] = old
                setattr(self, name, new)

    def lookup(self, n: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self._grow(int(n.max()) if n.size else 0)
        todo = np.isnan(self.mean[n, k])
        if np.any(todo):
            pairs = np.unique(np.stack([n[todo], k[todo]], axis=1), axis=0)
            for lo in range(0, len(pairs), 256):
                nn, kk = pairs[lo:lo + 256, :1], pairs[lo:lo + 256, 1:]
                log_post = self.log_prior + kk * self.log_q + (nn - kk) * self.log_not_q
                log_post -= log_post.max(axis=1, keepdims=True)
                w = np.exp(log_post)
                w /= w.sum(axis=1, keepdims=True)
                # row-wise sums, not a matrix product: BLAS blocks its sums by the batch,
                # so a pair's value would depend on which other pairs share its batch
                m1 = (w * self.theta).sum(axis=1)
                self.mean[nn[:, 0], kk[:, 0]] = m1
                self.var[nn[:, 0], kk[:, 0]] = np.maximum(
                    (w * self.theta**2).sum(axis=1) - m1**2, 0.0)
        return self.mean[n, k], self.var[n, k]


@functools.lru_cache(maxsize=64)
def _posterior_table(e_plus: float, e_minus: float, a0: float, b0: float) -> _PosteriorTable:
    return _PosteriorTable(e_plus, e_minus, a0, b0)


def noisy_channel_posterior_moments(n, k, false_alarm: float, miss: float, *,
                                    prior: tuple[float, float] = (1.0, 1.0)):
    """Posterior mean and variance of an arm's true success probability.

    Parameters
    ----------
    n, k : array-like of int, one shape
        Trials of the arm and decoded successes among them.
    false_alarm, miss : float
        The channel's ``e+`` and ``e-`` (``e+ + e- < 1``).
    prior : tuple of float, default (1, 1)
        Beta prior ``(a0, b0)`` on the true success probability.

    Returns
    -------
    mean, variance : ndarray
        Of the shape of ``n``.
    """
    e_plus, e_minus = _check_rates(false_alarm, miss)
    a0 = check_float("prior[0]", prior[0], min_value=0.0, min_inclusive=False)
    b0 = check_float("prior[1]", prior[1], min_value=0.0, min_inclusive=False)
    n, k = _as_counts(n, k)
    return _posterior_table(e_plus, e_minus, a0, b0).lookup(n, k)


class RewardModel:
    """Base of the reward models; see the module docstring.

    Parameters
    ----------
    false_alarm, miss : float
        The channel's ``e+`` and ``e-``.
    """

    name = "base"
    #: Whether :meth:`rewards` needs the arm's counts.
    needs_counts = False

    def __init__(self, false_alarm: float = 0.0, miss: float = 0.0) -> None:
        self.false_alarm, self.miss = _check_rates(false_alarm, miss)

    @property
    def spread(self) -> float:
        """Width of the range of the per-trial rewards (1 for a perfect channel)."""
        return 1.0

    def rewards(self, observed, n_after, k_after) -> np.ndarray:
        """Per-trial scalar rewards for decoded outcomes.

        Parameters
        ----------
        observed : array-like of bool, shape (n,)
            Decoded outcomes (True: success).
        n_after, k_after : array-like of int, shape (n,)
            The arm's trials and decoded successes including this one.
        """
        raise NotImplementedError

    def mean(self, n, k) -> np.ndarray:
        """Estimate of each arm's true success probability from its counts."""
        raise NotImplementedError

    def std(self, n, k) -> np.ndarray:
        """Standard deviation of that estimate (posterior, or of the sample mean)."""
        raise NotImplementedError

    def sample(self, n, k, rng: np.random.Generator) -> np.ndarray:
        """One posterior-style draw of each arm's success probability."""
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(false_alarm={self.false_alarm:g}, miss={self.miss:g})"


class RawReward(RewardModel):
    """The decoded bit is the reward; estimates assume the channel is perfect."""

    name = "raw"

    def rewards(self, observed, n_after=None, k_after=None) -> np.ndarray:
        return np.asarray(observed, dtype=bool).astype(float)

    def mean(self, n, k) -> np.ndarray:
        n, k = _as_counts(n, k)
        return (k + 1.0) / (n + 2.0)

    def std(self, n, k) -> np.ndarray:
        n, k = _as_counts(n, k)
        a, b = k + 1.0, n - k + 1.0
        return np.sqrt(a * b / ((a + b) ** 2 * (a + b + 1.0)))

    def sample(self, n, k, rng: np.random.Generator) -> np.ndarray:
        n, k = _as_counts(n, k)
        return rng.beta(k + 1.0, n - k + 1.0)


class SurrogateReward(RewardModel):
    """Wang, Liu & Li (2020)'s unbiased surrogate reward (see the module docstring).

    Estimates are the mean surrogate reward ``(k / n - e-) / D`` (0.5 for an untried
    arm) with the standard error ``0.5 / (D sqrt(n))`` of a mean of two-valued rewards
    ``1 / D`` apart; :meth:`sample` draws from the normal of that mean and error.
    """

    name = "surrogate"

    @property
    def spread(self) -> float:
        return 1.0 / (1.0 - self.false_alarm - self.miss)

    def rewards(self, observed, n_after=None, k_after=None) -> np.ndarray:
        low, high = surrogate_rewards(self.false_alarm, self.miss)
        return np.where(np.asarray(observed, dtype=bool), high, low)

    def mean(self, n, k) -> np.ndarray:
        n, k = _as_counts(n, k)
        d = 1.0 - self.false_alarm - self.miss
        rate = np.divide(k, n, out=np.zeros(n.shape), where=n > 0)
        return np.where(n > 0, (rate - self.miss) / d, 0.5)

    def std(self, n, k) -> np.ndarray:
        n, k = _as_counts(n, k)
        return 0.5 * self.spread / np.sqrt(np.maximum(n, 1))

    def sample(self, n, k, rng: np.random.Generator) -> np.ndarray:
        return self.mean(n, k) + self.std(n, k) * rng.standard_normal(np.shape(n))


class NoisyChannelPosterior(RewardModel):
    """The Bayesian noisy-channel posterior of each arm's success probability.

    Parameters
    ----------
    false_alarm, miss : float
        The channel's ``e+`` and ``e-``.
    prior : tuple of float, default (1, 1)
        The Beta prior ``(a0, b0)``.
    """

    name = "posterior"
    needs_counts = True

    def __init__(self, false_alarm: float = 0.0, miss: float = 0.0,
                 prior: tuple[float, float] = (1.0, 1.0)) -> None:
        super().__init__(false_alarm, miss)
        self.prior = (check_float("prior[0]", prior[0], min_value=0.0, min_inclusive=False),
                      check_float("prior[1]", prior[1], min_value=0.0, min_inclusive=False))

    @property
    def spread(self) -> float:
        return 1.0 / (1.0 - self.false_alarm - self.miss)

    def _moments(self, n, k):
        return noisy_channel_posterior_moments(n, k, self.false_alarm, self.miss,
                                               prior=self.prior)

    def rewards(self, observed, n_after, k_after) -> np.ndarray:
        return self.mean(n_after, k_after)

    def mean(self, n, k) -> np.ndarray:
        return self._moments(n, k)[0]

    def std(self, n, k) -> np.ndarray:
        return np.sqrt(self._moments(n, k)[1])

    def sample(self, n, k, rng: np.random.Generator) -> np.ndarray:
        mean, var = self._moments(n, k)
        # Beta with the posterior's mean and variance: a + b = m (1 - m) / v - 1
        var = np.clip(var, 1e-12, mean * (1.0 - mean) * (1.0 - 1e-9))
        total = mean * (1.0 - mean) / var - 1.0
        return rng.beta(np.maximum(mean * total, 1e-6), np.maximum((1.0 - mean) * total, 1e-6))


_MODELS = {"raw": RawReward, "surrogate": SurrogateReward, "posterior": NoisyChannelPosterior}


def make_reward_model(name: str, false_alarm: float = 0.0, miss: float = 0.0) -> RewardModel:
    """Return the reward model ``name`` (one of :data:`REWARD_MODELS`) for a channel."""
    check_option("reward", name, REWARD_MODELS)
    return _MODELS[name](false_alarm, miss)


def check_observed(observed, n: int) -> np.ndarray:
    """Return decoded outcomes as a bool array of shape (n,), else raise InputError.

    Accepts bools or the numbers 0 and 1; NaN and other values are refused.
    """
    arr = np.asarray(observed)
    if arr.shape != (n,):
        raise InputError(f"observed must have shape ({n},); got {arr.shape}.")
    if arr.dtype == bool:
        return arr
    values = arr.astype(float)
    if np.any(~np.isfinite(values)):
        raise InputError("observed must be finite 0/1 or bool; got NaN or infinity.")
    if np.any((values != 0.0) & (values != 1.0)):
        bad = values[(values != 0.0) & (values != 1.0)][0]
        raise InputError(f"observed must hold only 0/1 or bool; got {bad:g}.")
    return values.astype(bool)

