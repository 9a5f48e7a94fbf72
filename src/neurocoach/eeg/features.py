"""Features of seed 000 (section III.E): wavelet energies and adaptive AR parameters.

Both transformers take epochs ``(n_epochs, n_channels, n_times)`` (volts) and return a
2-D feature matrix ``(n_epochs, n_features)``, channel-major (all features of the first
channel, then the next channel, ...).

:class:`WaveletEnergy`
    Discrete wavelet decomposition with PyWavelets (:func:`pywt.wavedec`, ``db4``,
    5 levels) and the percentage of energy in the chosen detail levels (the 4th and
    5th in the paper, after its ref. [29]). At 200 Hz detail level ``j`` spans roughly
    ``100/2^j`` to ``100/2^(j-1)`` Hz: D3 12.5-25 Hz (beta), D4 6.25-12.5 Hz
    (mu/alpha), D5 3.1-6.25 Hz (theta).

:class:`AARFeatures`
    Adaptive autoregressive (AAR) parameters estimated sample by sample with the
    Kalman filter of Schlögl (2000), *The electroencephalogram and the adaptive
    autoregressive model: theory and applications* (Shaker, Aachen), ch. 3. No
    maintained Python library provides AAR estimation, so the recursion is written
    here, vectorised over epochs and channels. The model is

    ``y(t) = a_1(t) y(t-1) + ... + a_p(t) y(t-p) + e(t)``

    with a random-walk state ``a(t) = a(t-1) + w(t)``. One update, with update
    coefficient ``UC`` and ``Y(t) = [y(t-1), ..., y(t-p)]``::

        e    = y(t) - a(t-1) . Y            # one-step prediction error
        V    = (1 - UC) V + UC e^2           # innovation variance
        Q    = Y' A Y + V
        k    = A Y / Q                        # Kalman gain
        a(t) = a(t-1) + k e
        A    = A - k Y' A
        A    = A + (UC / p) trace(A) I        # system noise

    (the update variants ``aMode=2, vMode=1`` in the numbering of the reference
    implementation ``aar.m`` of the BioSig/TSA toolbox), starting from ``a = 0``,
    ``A = I``, ``V = 1`` on each channel standardised to
    unit variance over the window (the AAR coefficients are scale-free; the
    standardisation only makes ``A = I, V = 1`` a sensible start for data in volts).

Neither transformer is run through ``parametrize_with_checks``: both take the 3-D
epochs convention, see :mod:`neurocoach.eeg.preprocess` for why; their contract is
tested by hand.
"""

from __future__ import annotations

import functools
import logging
import warnings
from collections.abc import Sequence

import numpy as np
import pywt
from sklearn.base import BaseEstimator, TransformerMixin

from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.eeg.preprocess import _check_same_channels, check_epochs, check_fitted

__all__ = ["WaveletEnergy", "AARFeatures", "AAR", "BinMeans", "wavelet_energy_percent",
           "aar_kalman"]

logger = logging.getLogger(__name__)


# ---------------------------------------------------------------------------------------
# wavelets
# ---------------------------------------------------------------------------------------


@functools.cache
def _discrete_wavelets() -> tuple[str, ...]:
    """PyWavelets' discrete wavelet names (a list it builds anew on every call)."""
    return tuple(pywt.wavelist(kind="discrete"))


def _wavedec(x: np.ndarray, wavelet: str, level: int, mode: str) -> list[np.ndarray]:
    with warnings.catch_warnings():
        # pywt warns when level exceeds dwt_max_level; the paper uses 5 levels on
        # short windows on purpose and WaveletEnergy.fit logs it once instead.
        warnings.filterwarnings("ignore", message=".*Level value of .* is too high.*")
        return pywt.wavedec(x, wavelet, mode=mode, level=level, axis=-1)


def wavelet_energy_percent(
    x: np.ndarray, wavelet: str = "db4", level: int = 5, mode: str = "periodization"
) -> np.ndarray:
    """Percentage of coefficient energy in every level of a DWT.

    Parameters
    ----------
    x : ndarray, shape (..., n_times)
        Signal (any unit; percentages are unit-free).
    wavelet, level, mode
        As for :func:`pywt.wavedec`.

    Returns
    -------
    ndarray, shape (..., level + 1)
        Index 0 is the approximation ``A_level``; index ``j`` (1..level) is the
        detail level ``D_j``. Each row sums to 100 (0 for an all-zero signal).
    """
    coeffs = _wavedec(np.asarray(x, dtype=float), wavelet, level, mode)
    # wavedec returns [A_L, D_L, D_L-1, ..., D_1]; reorder to [A_L, D_1, ..., D_L]
    energies = [np.sum(c**2, axis=-1) for c in coeffs]
    ordered = np.stack([energies[0]] + energies[:0:-1], axis=-1)
    total = ordered.sum(axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        pct = np.where(total > 0, 100.0 * ordered / total, 0.0)
    return pct


class WaveletEnergy(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Percentage of wavelet energy in chosen detail levels, per channel.

    Parameters
    ----------
    wavelet : str
        Mother wavelet for :func:`pywt.wavedec` (default ``'db4'``, seed 000).
    level : int
        Decomposition depth (default 5).
    details : sequence of int
        Detail levels whose energy share is returned (default ``(4, 5)``, seed 000).
    mode : str
        Signal extension of :func:`pywt.wavedec`. Default ``'periodization'``: the
        orthogonal transform, so the coefficient energies add up to the signal
        energy and a "percentage of energy" is one of the window's energy.
    include_coefficients : bool
        Also append the raw coefficients of the chosen detail levels (volts), as the
        paper's 114-per-channel "wavelet coefficient" feature suggests. The 114 cannot
        be reproduced from the windows the paper describes: D4 + D5 of a 1 s window at
        200 Hz hold 19 + 13 = 32 coefficients (MATLAB's default symmetric extension)
        or 20 (periodization); 114 needs a 1079-1094-sample window (about 5.4 s)
        with symmetric extension, or all five detail levels of a 115-116-sample
        window with periodization. We keep the two energy percentages the text
        names (and these coefficients as an option).
    output : {'percent', 'log_energy'}
        ``'percent'`` (default, seed 000): each level's share of the total
        coefficient energy, in %. It is blind to a power change that leaves the
        spectral shape alone, such as an ERD that lowers mu and beta together.
        ``'log_energy'`` (our variant): ``log10`` of each level's energy (sum of
        squared coefficients, V^2), which does see such a change.

    Attributes
    ----------
    n_channels_in_ : int
        Channels seen in ``fit``.
    n_times_in_ : int
        Samples per epoch seen in ``fit``.
    n_coefficients_ : int
        Coefficients appended per channel (0 unless ``include_coefficients``).
    n_features_out_ : int
        Output width, ``n_channels * (len(details) + n_coefficients_)``.

    Notes
    -----
    Output shape ``(n_epochs, n_channels * len(details))``; channel-major, for
    each channel the percentages (or log energies) in the order of ``details``, then
    (optionally) the coefficients of each chosen level in the same order.
    """

    def __init__(
        self,
        wavelet: str = "db4",
        level: int = 5,
        details: Sequence[int] = (4, 5),
        mode: str = "periodization",
        include_coefficients: bool = False,
        output: str = "percent",
    ) -> None:
        self.wavelet = wavelet
        self.level = level
        self.details = details
        self.mode = mode
        self.include_coefficients = include_coefficients
        self.output = output

    def _validate(self) -> tuple[int, list[int]]:
        check_option("wavelet", self.wavelet, _discrete_wavelets())
        check_option("mode", self.mode, pywt.Modes.modes)
        check_option("include_coefficients", self.include_coefficients, (True, False))
        check_option("output", self.output, ("percent", "log_energy"))
        level = check_int("level", self.level, min_value=1, max_value=12)
        details = [check_int("details", d, min_value=1, max_value=level)
                   for d in np.atleast_1d(np.asarray(self.details, dtype=object))]
        if not details:
            raise InputError("details must name at least one level; got none.")
        return level, details

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> WaveletEnergy:
        """Validate the parameters against the epoch length; returns ``self``."""
        level, details = self._validate()
        X = check_epochs(X)
        max_level = pywt.dwt_max_level(X.shape[2], pywt.Wavelet(self.wavelet).dec_len)
        if level > max_level:
            logger.debug(
                "WaveletEnergy: level %d exceeds pywt's boundary-free maximum %d for %d "
                "samples; the deepest levels are dominated by edge handling.",
                level, max_level, X.shape[2],
            )
        self.n_channels_in_ = X.shape[1]
        self.n_times_in_ = X.shape[2]
        if self.include_coefficients:
            probe = _wavedec(np.zeros(X.shape[2]), self.wavelet, level, self.mode)
            self.n_coefficients_ = int(sum(probe[level - d + 1].size for d in details))
        else:
            self.n_coefficients_ = 0
        self.n_features_out_ = self.n_channels_in_ * (len(details) + self.n_coefficients_)
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return the features, shape ``(n_epochs, n_features_out_)``."""
        check_fitted(self)
        level, details = self._validate()
        X = check_epochs(X, transform=True)
        _check_same_channels(self, X)
        if X.shape[2] != self.n_times_in_:
            raise InputError(
                f"X has {X.shape[2]} samples per epoch but WaveletEnergy was fitted "
                f"with {self.n_times_in_}."
            )
        coeffs = _wavedec(X, self.wavelet, level, self.mode)  # each (n, ch, n_c)
        energies = np.stack([np.sum(c**2, axis=-1) for c in coeffs], axis=-1)
        # coeffs index of detail level d is level - d + 1
        chosen = [level - d + 1 for d in details]
        if self.output == "percent":
            total = energies.sum(axis=-1, keepdims=True)
            with np.errstate(invalid="ignore", divide="ignore"):
                values = np.where(total > 0, 100.0 * energies / total, 0.0)
        else:
            tiny = np.finfo(float).tiny
            values = np.log10(np.maximum(energies, tiny))
        parts = [values[..., chosen]]
        if self.include_coefficients:
            parts.append(np.concatenate([coeffs[level - d + 1] for d in details], axis=-1))
        feats = np.concatenate(parts, axis=-1)  # (n, ch, per-channel)
        return feats.reshape(X.shape[0], -1)


# ---------------------------------------------------------------------------------------
# adaptive autoregressive parameters
# ---------------------------------------------------------------------------------------


def aar_kalman(y: np.ndarray, order: int = 7, update_coefficient: float = 0.0085) -> np.ndarray:
    """Adaptive AR coefficients of many series by Kalman filtering (Schlögl 2000).

    Parameters
    ----------
    y : ndarray, shape (n_series, n_times)
        Signals; each row is standardised (zero mean, unit variance) first.
    order : int
        Model order ``p``.
    update_coefficient : float
        ``UC`` in (0, 1): larger adapts faster and fluctuates more; the memory of
        the estimator is roughly ``1/UC`` samples.

    Returns
    -------
    ndarray, shape (n_series, n_times, order)
        ``a(t)`` after each sample, with the convention
        ``y(t) = sum_k a_k y(t-k) + e(t)`` (so a stable AR(1) with pole 0.9 has
        ``a_1 = +0.9``).
    """
    p = check_int("order", order, min_value=1, max_value=64)
    uc = check_float("update_coefficient", update_coefficient, min_value=0.0,
                     max_value=1.0, min_inclusive=False, max_inclusive=False)
    y = np.asarray(y, dtype=float)
    if y.ndim != 2:
        raise InputError(f"y must have shape (n_series, n_times); got {y.shape}.")
    n, T = y.shape
    y = y - y.mean(axis=1, keepdims=True)
    sd = y.std(axis=1, keepdims=True)
    y = np.divide(y, sd, out=np.zeros_like(y), where=sd > 0)
    # lagged regressors, time-major so that each step reads and writes contiguous
    # memory: lags[t, :, k] = y[:, t-1-k] (zero before the start)
    padded = np.concatenate([np.zeros((n, p)), y], axis=1)
    lags = np.ascontiguousarray(
        np.lib.stride_tricks.sliding_window_view(padded, p, axis=1)[:, :T, ::-1]
        .transpose(1, 0, 2))
    y_t = np.ascontiguousarray(y.T)
    a = np.zeros((n, p))
    A = np.broadcast_to(np.eye(p), (n, p, p)).copy()
    diagonal = A.reshape(n, p * p)[:, :: p + 1]  # a view: writes go to A's diagonal
    V = np.ones(n)
    out = np.empty((T, n, p))
    for t in range(T):
        Y = lags[t]
        e = y_t[t] - np.einsum("nk,nk->n", a, Y)
        AY = np.einsum("nij,nj->ni", A, Y)
        V *= 1.0 - uc
        V += uc * e * e
        k = AY / (np.einsum("nk,nk->n", Y, AY) + V)[:, None]
        a += k * e[:, None]
        A -= k[:, :, None] * AY[:, None, :]
        diagonal += (uc / p) * diagonal.sum(axis=1)[:, None]  # A += (UC/p) tr(A) I
        out[t] = a
    return out.transpose(1, 0, 2)


class AARFeatures(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Adaptive autoregressive parameters per channel (Kalman filter, Schlögl 2000).

    Parameters
    ----------
    order : int
        AR model order (default 7, seed 000).
    update_coefficient : float
        Kalman update coefficient ``UC`` (default 0.0085; memory ~1/UC = 118 samples
        = 0.6 s at 200 Hz, shorter than the 0.8-1 s windows of seed 000). Left as is:
        0.03 and 0.05 did no better on simulated ErrP windows.
    summary : {'mean_second_half', 'last'}
        How the per-sample estimates of a window become one feature vector.
        ``'mean_second_half'`` (default): the mean of ``a(t)`` over the second half
        of the window. The first half is spent converging from ``a = 0``, and the
        mean over many samples is far less noisy than one sample of the random-walk
        estimate, while it still only uses samples up to the window's end (so it is
        available online at decision time). ``'last'``: ``a(t)`` at the last sample.

    Attributes
    ----------
    n_channels_in_ : int
        Channels seen in ``fit``.
    n_features_out_ : int
        ``n_channels * order``.

    Notes
    -----
    Output shape ``(n_epochs, n_channels * order)``, channel-major:
    ``[a_1..a_p of channel 0, a_1..a_p of channel 1, ...]``. Coefficients are
    dimensionless.
    """

    def __init__(
        self,
        order: int = 7,
        update_coefficient: float = 0.0085,
        summary: str = "mean_second_half",
    ) -> None:
        self.order = order
        self.update_coefficient = update_coefficient
        self.summary = summary

    def _validate(self) -> tuple[int, float]:
        order = check_int("order", self.order, min_value=1, max_value=64)
        uc = check_float("update_coefficient", self.update_coefficient, min_value=0.0,
                         max_value=1.0, min_inclusive=False, max_inclusive=False)
        check_option("summary", self.summary, ("mean_second_half", "last"))
        return order, uc

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> AARFeatures:
        """Validate the parameters; returns ``self``."""
        order, _ = self._validate()
        X = check_epochs(X)
        if X.shape[2] <= 2 * order:
            raise InputError(
                f"AAR of order {order} needs more than {2 * order} samples per epoch; "
                f"got {X.shape[2]}."
            )
        self.n_channels_in_ = X.shape[1]
        self.n_features_out_ = X.shape[1] * order
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return the AAR features, shape (n_epochs, n_channels * order)."""
        check_fitted(self)
        order, uc = self._validate()
        X = check_epochs(X, transform=True)
        _check_same_channels(self, X)
        n, ch, T = X.shape
        a = aar_kalman(X.reshape(n * ch, T), order, uc)  # (n*ch, T, p)
        if self.summary == "last":
            feats = a[:, -1, :]
        else:
            feats = a[:, T // 2 :, :].mean(axis=1)
        return feats.reshape(n, ch * order)


class BinMeans(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Time-domain features: each channel's mean over consecutive bins of samples.

    The classic single-trial ErrP feature (Ferrez & Millán 2008; Chavarriaga, Sobolewski
    & Millán 2014): the low-passed waveform itself, down-sampled. Averaging ``bin_samples``
    samples is a boxcar low-pass before the down-sampling.

    Parameters
    ----------
    bin_samples : int, default 10
        Samples per bin (10 at 200 Hz: 50 ms, a 20 Hz feature rate).

    Attributes
    ----------
    n_channels_in_, n_times_in_ : int
        Epoch shape seen in ``fit``; trailing samples that do not fill a bin are dropped.
    """

    def __init__(self, bin_samples: int = 10) -> None:
        self.bin_samples = bin_samples

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> BinMeans:
        """Record the epoch shape; returns ``self``."""
        X = check_epochs(X)
        check_int("bin_samples", self.bin_samples, min_value=1, max_value=X.shape[2])
        self.n_channels_in_, self.n_times_in_ = X.shape[1], X.shape[2]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return bin means, shape (n_epochs, n_channels * (n_times // bin_samples))."""
        check_fitted(self)
        X = check_epochs(X, transform=True)
        if X.shape[1:] != (self.n_channels_in_, self.n_times_in_):
            raise InputError(
                f"X must have epochs of shape {(self.n_channels_in_, self.n_times_in_)} "
                f"as in fit; got {X.shape[1:]}."
            )
        n_bins = X.shape[2] // self.bin_samples
        cut = X[:, :, : n_bins * self.bin_samples]
        return cut.reshape(X.shape[0], X.shape[1], n_bins, self.bin_samples).mean(-1).reshape(
            X.shape[0], -1)


class AAR(AARFeatures, auto_wrap_output_keys=None):
    """7th-order adaptive AR parameters per channel: the final estimate at the epoch's end.

    The estimator is the Kalman filter of :func:`aar_kalman` (Schlögl 2000; random-walk
    state, update coefficient ``UC = 0.0085`` by default, a memory of about
    ``1/UC = 118`` samples). Unlike :class:`AARFeatures`' default, the feature vector is
    ``a(T)``, the estimate after the epoch's last sample, so it uses nothing after the
    epoch (online-safe) and is what the Kalman AAR literature calls "the AAR parameters
    of a trial".

    Parameters
    ----------
    order : int
        Model order (default 7, seed 000).
    update_coefficient : float
        Kalman update coefficient ``UC`` in (0, 1).
    summary : {'last', 'mean_second_half'}
        ``'last'`` (default) as above; ``'mean_second_half'`` as in
        :class:`AARFeatures`.

    Notes
    -----
    Input ``(n_epochs, n_channels, n_times)``; output ``(n_epochs, n_channels * order)``,
    channel-major, coefficients in lag order ``a_1..a_p`` with the convention
    ``y(t) = a_1 y(t-1) + ... + a_p y(t-p) + e(t)`` (statsmodels' ``AutoReg`` sign).
    """

    def __init__(self, order: int = 7, update_coefficient: float = 0.0085,
                 summary: str = "last") -> None:
        super().__init__(order=order, update_coefficient=update_coefficient,
                         summary=summary)
