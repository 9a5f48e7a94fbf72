"""Seed 001's channel choice by ANOVA, as a transformer fitted on training folds only.

Seed 001 (section II.D) ran an ANOVA over "all the bipolar channels in the medial and
posterior regions" and kept the 15 with "more statistical difference". Done once on
the whole dataset before cross-validation, that choice sees the test folds; here it is
a scikit-learn transformer, so :func:`neurocoach.eeg.evaluation.cross_validate` refits
it on every training fold.

The score of a channel is the number of time samples, inside a post-stimulus window,
where a one-way ANOVA across the classes (scikit-learn's :func:`f_classif`) gives
p < ``alpha`` (the seed's 95 % level); ties are broken by the summed F statistic. The
counting rule is ours: the seed does not say how "more statistical difference" was
measured. The ANOVA itself is scikit-learn's; only the per-channel aggregation is
written here.

:data:`SEED001_CANDIDATE_PAIRS` is our reading of "the bipolar channels in the medial
and posterior regions": the seed's 15 chosen derivations plus the other neighbouring
pairs among its medial and posterior electrodes (T7/T8 and the frontal electrodes
that carry the eye-movement artifact left out, as the seed says).
"""

from __future__ import annotations

import logging

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.feature_selection import f_classif

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.eeg.montages import SEED001_BIPOLAR_PAIRS
from neurocoach.eeg.preprocess import check_epochs, fitted_epochs

__all__ = ["SEED001_CANDIDATE_PAIRS", "AnovaChannelSelector"]

logger = logging.getLogger(__name__)

SEED001_CANDIDATE_PAIRS: tuple[tuple[str, str], ...] = SEED001_BIPOLAR_PAIRS + (
    ("FC1", "C3"), ("FC2", "C4"), ("FC5", "C3"), ("FC6", "C4"), ("FCz", "FC1"),
    ("FCz", "FC2"), ("C3", "CP1"), ("C4", "CP2"), ("C3", "CP5"), ("C4", "CP6"),
    ("Cz", "CP1"), ("Cz", "CP2"), ("P3", "Pz"), ("P4", "Pz"), ("P7", "O1"),
    ("P8", "O2"), ("O1", "Oz"), ("O2", "Oz"),
)
"""33 candidate derivations ``(anode, cathode)`` over seed 001's medial and posterior
electrodes: its 15 chosen ones first, then 18 other neighbouring pairs."""


class AnovaChannelSelector(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Keep the ``n_channels`` channels whose samples differ most between classes.

    Parameters
    ----------
    n_channels : int
        Channels kept (default 15, seed 001's count).
    start_sample, stop_sample : int or None
        Samples of each epoch the ANOVA looks at (``[start, stop)``; default: all).
    alpha : float
        Significance level of each per-sample test (default 0.05).

    Attributes
    ----------
    scores_ : ndarray, shape (n_channels_in,)
        Number of significant samples per input channel.
    f_sum_ : ndarray, shape (n_channels_in,)
        Summed F statistic per channel (the tie-breaker).
    selected_ : ndarray of int, shape (n_channels,)
        Indices of the kept channels, best first.
    n_channels_in_ : int

    Notes
    -----
    Input ``(n_epochs, n_channels_in, n_times)``; output
    ``(n_epochs, n_channels, n_times)``, the kept channels best first.
    """

    def __init__(self, n_channels: int = 15, start_sample: int = 0,
                 stop_sample: int | None = None, alpha: float = 0.05) -> None:
        self.n_channels = n_channels
        self.start_sample = start_sample
        self.stop_sample = stop_sample
        self.alpha = alpha

    def fit(self, X: np.ndarray, y: np.ndarray) -> AnovaChannelSelector:
        """Score every channel on ``(X, y)`` and keep the best; returns ``self``."""
        X = check_epochs(X)
        y = np.asarray(y)
        if y.shape != (X.shape[0],):
            raise InputError(f"y has shape {y.shape}; expected ({X.shape[0]},), one label "
                             "per epoch.")
        if np.unique(y).size < 2:
            raise InputError("y has 1 class; the ANOVA channel choice needs at least two.")
        k = check_int("n_channels", self.n_channels, min_value=1, max_value=X.shape[1])
        alpha = check_float("alpha", self.alpha, min_value=0.0, max_value=1.0,
                            min_inclusive=False)
        start = check_int("start_sample", self.start_sample, min_value=0,
                          max_value=X.shape[2] - 1)
        stop = X.shape[2] if self.stop_sample is None else check_int(
            "stop_sample", self.stop_sample, min_value=start + 1, max_value=X.shape[2])
        n_epochs, n_ch, _ = X.shape
        W = X[:, :, start:stop]
        with np.errstate(divide="ignore", invalid="ignore"):
            F, p = f_classif(W.reshape(n_epochs, -1), y)
        F = np.nan_to_num(F).reshape(n_ch, -1)
        p = np.nan_to_num(p, nan=1.0).reshape(n_ch, -1)
        self.scores_ = (p < alpha).sum(axis=1)
        self.f_sum_ = F.sum(axis=1)
        order = np.lexsort((-self.f_sum_, -self.scores_))
        self.selected_ = order[:k]
        self.n_channels_in_ = n_ch
        logger.debug("ANOVA kept channels %s", self.selected_.tolist())
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return the kept channels, best first."""
        X = fitted_epochs(self, X)
        return X[:, self.selected_, :]
