"""Event-related features: time-window samples, flattening, xDAWN + tangent space.

* :class:`TimeWindowSamples`: seed 001's feature (section II.D): the band-passed
  signal of each channel between 0.15 and 0.7 s after the stimulus, subsampled to
  64 Hz, concatenated channel-major.
* seed 001's ANOVA channel choice is
  :class:`neurocoach.eeg.channel_selection.AnovaChannelSelector`.
* :func:`make_xdawn_tangent_space`: pyRiemann's :class:`~pyriemann.estimation.XdawnCovariances`
  (xDAWN spatial filters, class prototypes stacked with each epoch, Ledoit-Wolf
  covariance) followed by :class:`~pyriemann.tangentspace.TangentSpace` (Riemannian
  mean as reference point): the feature half of the pipeline that won the 2015
  Kaggle ErrP challenge (Barachant & Congedo).
"""

from __future__ import annotations

import logging

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.pipeline import Pipeline

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.eeg.preprocess import check_epochs, check_fitted, fitted_epochs

__all__ = ["TimeWindowSamples", "Flatten",
           "make_xdawn_tangent_space"]

logger = logging.getLogger(__name__)


class TimeWindowSamples(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Samples of a post-stimulus window at a lower rate, as a feature vector.

    Parameters
    ----------
    sfreq_hz : float
        Rate of the input epochs, Hz (default 256, seed 001).
    epoch_tmin_s : float
        Time of an epoch's first sample relative to the stimulus, s (e.g.
        ``epochs.tmin``; default -0.2).
    tmin_s, tmax_s : float
        Window, s after the stimulus, both ends included (default 0.15-0.7, seed 001).
    out_sfreq_hz : float
        Output rate (default 64 Hz); ``sfreq_hz / out_sfreq_hz`` must be an integer.
        Plain subsampling: low-pass first (seed 001's 10 Hz band does).

    Attributes
    ----------
    start_, stop_, step_ : int
        Sample slice taken from each epoch.
    n_features_out_ : int

    Notes
    -----
    Input ``(n_epochs, n_channels, n_times)`` volts; output
    ``(n_epochs, n_channels * n_window)`` volts, channel-major. With the defaults
    ``n_window = 36`` (0.15 s to 0.697 s in steps of 1/64 s).
    """

    def __init__(self, sfreq_hz: float = 256.0, epoch_tmin_s: float = -0.2,
                 tmin_s: float = 0.15, tmax_s: float = 0.7, out_sfreq_hz: float = 64.0
                 ) -> None:
        self.sfreq_hz = sfreq_hz
        self.epoch_tmin_s = epoch_tmin_s
        self.tmin_s = tmin_s
        self.tmax_s = tmax_s
        self.out_sfreq_hz = out_sfreq_hz

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> TimeWindowSamples:
        """Locate the window in the epochs; returns ``self``."""
        X = check_epochs(X)
        fs = check_float("sfreq_hz", self.sfreq_hz, min_value=0.0, min_inclusive=False)
        fo = check_float("out_sfreq_hz", self.out_sfreq_hz, min_value=0.0, max_value=fs,
                         min_inclusive=False)
        step = fs / fo
        if abs(step - round(step)) > 1e-9:
            raise InputError(f"sfreq_hz / out_sfreq_hz must be an integer; got {step:g}.")
        tmin = check_float("tmin_s", self.tmin_s)
        tmax = check_float("tmax_s", self.tmax_s, min_value=tmin, min_inclusive=False)
        t0 = check_float("epoch_tmin_s", self.epoch_tmin_s)
        start = int(round((tmin - t0) * fs))
        stop = int(np.floor((tmax - t0) * fs + 1e-9)) + 1
        if start < 0 or stop > X.shape[2]:
            raise InputError(
                f"window {tmin}-{tmax} s needs epochs from <= {tmin} s to >= {tmax} s; the "
                f"epochs span {t0:g} to {t0 + (X.shape[2] - 1) / fs:g} s.")
        self.start_, self.stop_, self.step_ = start, stop, int(round(step))
        self.n_channels_in_ = X.shape[1]
        self.n_times_in_ = X.shape[2]
        n_win = len(range(start, stop, self.step_))
        self.n_features_out_ = X.shape[1] * n_win
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return the window's samples, shape ``(n_epochs, n_features_out_)``."""
        X = fitted_epochs(self, X)
        if X.shape[2] != self.n_times_in_:
            raise InputError(f"X has {X.shape[2]} samples per epoch; fitted with "
                             f"{self.n_times_in_}.")
        return X[:, :, self.start_ : self.stop_ : self.step_].reshape(X.shape[0], -1)


class Flatten(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Epochs ``(n, ch, t)`` to rows ``(n, ch * t)`` (channel-major)."""

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> Flatten:
        """Record the epoch shape; returns ``self``."""
        X = check_epochs(X)
        self.shape_ = X.shape[1:]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return ``X.reshape(n, -1)``."""
        check_fitted(self, "shape_")
        X = check_epochs(X, transform=True)
        if X.shape[1:] != self.shape_:
            raise InputError(f"epochs of shape {X.shape[1:]}; fitted with {self.shape_}.")
        return X.reshape(X.shape[0], -1)


def make_xdawn_tangent_space(nfilter: int = 4) -> Pipeline:
    """xDAWN covariances (Ledoit-Wolf) then the Riemannian tangent space.

    Input epochs ``(n, ch, t)``; output ``(n, m (m + 1) / 2)`` with
    ``m = 2 * nfilter * n_classes`` (pyRiemann stacks the ``nfilter * n_classes``
    filtered class prototypes on the same number of filtered epoch channels).
    """
    from pyriemann.estimation import XdawnCovariances
    from pyriemann.tangentspace import TangentSpace

    nfilter = check_int("nfilter", nfilter, min_value=1, max_value=32)
    return Pipeline([("xdawn", XdawnCovariances(nfilter=nfilter, estimator="lwf",
                                                xdawn_estimator="lwf")),
                     ("tangent", TangentSpace(metric="riemann"))])
