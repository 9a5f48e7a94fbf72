"""Pre-processing of seed 000 (section III.D): common average reference, then an order-5
Chebyshev band-pass of 8-30 Hz, on every channel.

Everything works on epochs, arrays of shape ``(n_epochs, n_channels, n_times)`` in
volts. Bare-array functions come first; scikit-learn transformers wrap them so that a
:class:`sklearn.pipeline.Pipeline` can chain them with features and a classifier.

The paper states neither the Chebyshev type nor its ripple. We use **type I** (ripple
in the pass band, monotonic stop band, the usual meaning of "Chebyshev filter") with a
**0.5 dB** pass-band ripple, a common textbook value. ``order`` follows
:func:`scipy.signal.cheby1`: a band-pass of order ``N`` has ``2N`` poles. The band
edges of a Chebyshev type I filter are where the gain leaves the ripple band, i.e.
-``ripple_db`` dB, not -3 dB.

Why the transformers are not run through
:func:`sklearn.utils.estimator_checks.parametrize_with_checks`: those checks feed 2-D
``(n_samples, n_features)`` arrays, and these transformers take the 3-D epochs
convention; a 2-D array would be ambiguous (one epoch of channels x times, or many
epochs of one channel). Their estimator contract (``clone``, ``get_params``, ``fit``
returns ``self``, ``NotFittedError`` before ``fit``) is tested by hand instead.

The live loop calls these transformers on every window, so their ``transform`` checks
cost little: none of them names its output features, so they opt out of scikit-learn's
``set_output`` wrapper (``auto_wrap_output_keys=None``, its documented opt-out; the
wrapper could not wrap a 3-D array in a DataFrame anyway); :func:`check_fitted` replaces
scikit-learn's fitted check with a look-up of the transformer's own fitted attribute; and
in ``transform`` :func:`check_epochs` leaves out the finiteness scan under
scikit-learn's ``assume_finite`` (as scikit-learn's own ``check_array`` does), which the
live loop sets for windows its buffer has checked.
"""

from __future__ import annotations

import functools
import logging
from collections.abc import Sequence

import numpy as np
import scipy.signal
import sklearn
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.exceptions import NotFittedError

from neurocoach._validate import InputError, check_float, check_int, check_option

__all__ = [
    "check_epochs",
    "check_fitted",
    "common_average_reference",
    "chebyshev_bandpass_sos",
    "apply_sos",
    "CommonAverageReference",
    "ChebyshevBandpass",
    "PickChannels",
    "TimeWindow",
]

logger = logging.getLogger(__name__)

DEFAULT_RIPPLE_DB = 0.5
"""Pass-band ripple of the Chebyshev type I band-pass, dB (unstated in the paper)."""


def check_epochs(X: object, name: str = "X", *, transform: bool = False) -> np.ndarray:
    """Return ``X`` as a finite float array of shape (n_epochs, n_channels, n_times).

    Parameters
    ----------
    X : array-like, shape (n_epochs, n_channels, n_times)
    name : str
        What the error messages call it.
    transform : bool
        True in a fitted transformer's ``transform``: there, under
        ``sklearn.config_context(assume_finite=True)``, NaN and inf are not looked for
        (the live loop's windows, which its buffer has checked). ``fit`` and every other
        caller always look.

    Raises
    ------
    InputError
        If ``X`` is not 3-D, is empty, or holds NaN/inf.
    """
    try:
        arr = np.asarray(X, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric array; got {type(X).__name__}.") from None
    if arr.ndim != 3:
        raise InputError(
            f"{name} must be epochs of shape (n_epochs, n_channels, n_times); "
            f"got shape {arr.shape}."
        )
    if arr.shape[0] < 1 or arr.shape[1] < 1 or arr.shape[2] < 1:
        raise InputError(f"{name} must not be empty; got shape {arr.shape}.")
    if not (transform and sklearn.get_config()["assume_finite"]) and not np.isfinite(
            arr).all():
        raise InputError(f"{name} must be finite (no NaN or inf).")
    return arr


def check_fitted(est: BaseEstimator, attribute: str = "n_channels_in_") -> None:
    """Raise scikit-learn's ``NotFittedError`` unless ``est`` holds ``attribute``.

    It replaces :func:`sklearn.utils.validation.check_is_fitted` in these transformers'
    ``transform``: the same decision for them (``attribute`` is one that their own
    ``fit`` sets), without scikit-learn's estimator tags and attribute scan on every call.

    Parameters
    ----------
    est : fitted transformer of this package
    attribute : str
        The fitted attribute its ``fit`` sets.

    Raises
    ------
    sklearn.exceptions.NotFittedError
        If ``est`` has no ``attribute``.
    """
    if attribute not in vars(est):
        raise NotFittedError(f"This {type(est).__name__} instance is not fitted yet. Call "
                             "'fit' with appropriate arguments before using this estimator.")


def _check_same_channels(est: BaseEstimator, X: np.ndarray) -> None:
    if X.shape[1] != est.n_channels_in_:
        raise InputError(
            f"X has {X.shape[1]} channels but {type(est).__name__} was fitted with "
            f"{est.n_channels_in_}."
        )


def fitted_epochs(est: BaseEstimator, X: object) -> np.ndarray:
    """The checks every fitted epochs transformer makes in ``transform``.

    Raises ``NotFittedError`` if ``est`` is not fitted, :class:`InputError` if ``X`` is
    not valid epochs or has another channel count than in ``fit``; returns ``X`` as an
    array of shape (n_epochs, n_channels, n_times).
    """
    check_fitted(est)
    X = check_epochs(X, transform=True)
    _check_same_channels(est, X)
    return X


# ---------------------------------------------------------------------------------------
# bare functions
# ---------------------------------------------------------------------------------------


def common_average_reference(x: np.ndarray) -> np.ndarray:
    """Subtract the instantaneous mean over channels.

    Parameters
    ----------
    x : ndarray, shape (..., n_channels, n_times)
        EEG in volts (one epoch or a stack of epochs).

    Returns
    -------
    ndarray, same shape
        Re-referenced EEG; its mean over channels is zero at every sample.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim < 2:
        raise InputError(f"x must have shape (..., n_channels, n_times); got {x.shape}.")
    return x - x.mean(axis=-2, keepdims=True)


def chebyshev_bandpass_sos(
    l_freq_hz: float,
    h_freq_hz: float,
    sfreq_hz: float,
    order: int = 5,
    ripple_db: float = DEFAULT_RIPPLE_DB,
) -> np.ndarray:
    """Design a Chebyshev type I band-pass as second-order sections.

    Parameters
    ----------
    l_freq_hz, h_freq_hz : float
        Band edges in Hz (gain -``ripple_db`` dB there), ``0 < l < h < sfreq/2``.
    sfreq_hz : float
        Sampling rate in Hz.
    order : int
        Order ``N`` of :func:`scipy.signal.cheby1`; the band-pass has ``2N`` poles.
    ripple_db : float
        Peak-to-peak pass-band ripple in dB.

    Returns
    -------
    ndarray, shape (order, 6)
        Second-order sections for :func:`scipy.signal.sosfilt`.
    """
    sfreq_hz = check_float("sfreq_hz", sfreq_hz, min_value=0.0, min_inclusive=False)
    nyq = sfreq_hz / 2.0
    l_freq_hz = check_float("l_freq_hz", l_freq_hz, min_value=0.0, max_value=nyq,
                            min_inclusive=False, max_inclusive=False)
    h_freq_hz = check_float("h_freq_hz", h_freq_hz, min_value=l_freq_hz, max_value=nyq,
                            min_inclusive=False, max_inclusive=False)
    order = check_int("order", order, min_value=1, max_value=20)
    ripple_db = check_float("ripple_db", ripple_db, min_value=0.0, max_value=10.0,
                            min_inclusive=False)
    return scipy.signal.cheby1(
        order, ripple_db, [l_freq_hz, h_freq_hz], btype="bandpass", fs=sfreq_hz,
        output="sos",
    )


@functools.lru_cache(maxsize=64)
def _step_state(sos_bytes: bytes, shape: tuple[int, ...]) -> np.ndarray:
    """:func:`scipy.signal.sosfilt_zi` of a filter, computed once per filter (read-only)."""
    zi = scipy.signal.sosfilt_zi(np.frombuffer(sos_bytes, np.float64).reshape(shape))
    zi.setflags(write=False)
    return zi


def apply_sos(
    sos: np.ndarray, x: np.ndarray, *, causal: bool = True, initial_state: str = "zero"
) -> np.ndarray:
    """Filter along the last axis with second-order sections.

    Parameters
    ----------
    sos : ndarray, shape (n_sections, 6)
        Filter, e.g. from :func:`chebyshev_bandpass_sos`.
    x : ndarray, shape (..., n_times)
        Signal in volts.
    causal : bool
        True: :func:`scipy.signal.sosfilt`, one forward pass (what an online system
        can do; phase delay). False: :func:`scipy.signal.sosfiltfilt`, zero phase,
        offline only (uses future samples).
    initial_state : {'zero', 'step'}
        Causal filter state at the first sample. ``'zero'``: at rest (a step from 0
        to ``x[..., 0]`` rings through the filter). ``'step'``: the steady state for
        a constant input equal to ``x[..., 0]``
        (``scipy.signal.sosfilt_zi(sos) * x[..., 0]``), which removes that ringing
        and uses nothing but the first sample. Ignored when ``causal=False``.

    Returns
    -------
    ndarray, same shape as ``x``
    """
    check_option("initial_state", initial_state, ("zero", "step"))
    x = np.asarray(x, dtype=float)
    if not causal:
        return scipy.signal.sosfiltfilt(sos, x, axis=-1)
    if initial_state == "zero":
        return scipy.signal.sosfilt(sos, x, axis=-1)
    exact = np.ascontiguousarray(sos, dtype=np.float64)
    zi0 = _step_state(exact.tobytes(), exact.shape)  # (n_sections, 2), for a unit step
    lead = x.shape[:-1]
    zi = zi0.reshape((zi0.shape[0],) + (1,) * len(lead) + (2,)) * x[..., 0][None, ..., None]
    y, _ = scipy.signal.sosfilt(sos, x, axis=-1, zi=zi)
    return y


# ---------------------------------------------------------------------------------------
# transformers
# ---------------------------------------------------------------------------------------


class CommonAverageReference(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Common average reference of epochs (stateless).

    Input and output shape ``(n_epochs, n_channels, n_times)``, volts. See
    :func:`common_average_reference`.

    Attributes
    ----------
    n_channels_in_ : int
        Number of channels seen in ``fit``.
    """

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> CommonAverageReference:
        """Record the channel count; returns ``self``."""
        X = check_epochs(X)
        self.n_channels_in_ = X.shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Re-reference; shape unchanged."""
        X = fitted_epochs(self, X)
        return common_average_reference(X)


class ChebyshevBandpass(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Chebyshev type I band-pass of every channel of every epoch.

    Parameters
    ----------
    l_freq_hz, h_freq_hz : float
        Band edges in Hz (default 8-30 Hz, seed 000).
    sfreq_hz : float
        Sampling rate in Hz (default 200).
    order : int
        :func:`scipy.signal.cheby1` order (default 5, seed 000); ``2*order`` poles.
    ripple_db : float
        Pass-band ripple in dB (default 0.5; unstated in the paper).
    causal : bool
        True (default): forward :func:`scipy.signal.sosfilt`, as online. False:
        zero-phase :func:`scipy.signal.sosfiltfilt`, offline only.
    initial_state : {'step', 'zero'}
        Causal start-up state, see :func:`apply_sos`. Default ``'step'``: each epoch
        starts as if its first sample had always been there, which avoids a large
        start-up ring when an epoch is a short window of ongoing EEG.

    Attributes
    ----------
    sos_ : ndarray, shape (order, 6)
        The designed filter.
    n_channels_in_ : int
        Number of channels seen in ``fit``.
    """

    def __init__(
        self,
        l_freq_hz: float = 8.0,
        h_freq_hz: float = 30.0,
        sfreq_hz: float = 200.0,
        order: int = 5,
        ripple_db: float = DEFAULT_RIPPLE_DB,
        causal: bool = True,
        initial_state: str = "step",
    ) -> None:
        self.l_freq_hz = l_freq_hz
        self.h_freq_hz = h_freq_hz
        self.sfreq_hz = sfreq_hz
        self.order = order
        self.ripple_db = ripple_db
        self.causal = causal
        self.initial_state = initial_state

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> ChebyshevBandpass:
        """Design the filter (the data only fixes the channel count); returns ``self``."""
        check_option("causal", self.causal, (True, False))
        check_option("initial_state", self.initial_state, ("zero", "step"))
        X = check_epochs(X)
        self.sos_ = chebyshev_bandpass_sos(
            self.l_freq_hz, self.h_freq_hz, self.sfreq_hz, self.order, self.ripple_db
        )
        self.n_channels_in_ = X.shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Filter along time; shape unchanged, volts."""
        X = fitted_epochs(self, X)
        if not self.causal:
            padlen = 3 * (2 * self.sos_.shape[0] + 1)
            if X.shape[2] <= padlen:
                raise InputError(
                    f"zero-phase filtering needs more than {padlen} samples; "
                    f"got {X.shape[2]}."
                )
        return apply_sos(self.sos_, X, causal=self.causal, initial_state=self.initial_state)


class PickChannels(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Keep some channels of each epoch, in the given order.

    Parameters
    ----------
    indices : sequence of int
        Channel indices into axis 1 of the input.

    Attributes
    ----------
    indices_ : ndarray of int
        Validated indices.
    n_channels_in_ : int
        Number of channels seen in ``fit``.
    """

    def __init__(self, indices: Sequence[int] = (0,)) -> None:
        self.indices = indices

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> PickChannels:
        """Check the indices against the channel count; returns ``self``."""
        X = check_epochs(X)
        idx = [check_int("indices", i, min_value=0, max_value=X.shape[1] - 1)
               for i in np.atleast_1d(np.asarray(self.indices, dtype=object))]
        if not idx:
            raise InputError("indices must name at least one channel; got none.")
        self.indices_ = np.asarray(idx, dtype=int)
        self.n_channels_in_ = X.shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return ``X[:, indices]``, shape (n_epochs, len(indices), n_times)."""
        X = fitted_epochs(self, X)
        return X[:, self.indices_, :]


class TimeWindow(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Crop the time axis of each epoch to ``[start_sample, stop_sample)``.

    Parameters
    ----------
    start_sample : int
        First sample kept (default 0).
    stop_sample : int or None
        One past the last sample kept; None keeps up to the end.

    Attributes
    ----------
    n_times_in_ : int
        Number of samples per epoch seen in ``fit``.
    n_channels_in_ : int
        Number of channels seen in ``fit``.
    """

    def __init__(self, start_sample: int = 0, stop_sample: int | None = None) -> None:
        self.start_sample = start_sample
        self.stop_sample = stop_sample

    def _bounds(self, n_t: int) -> tuple[int, int]:
        start = check_int("start_sample", self.start_sample, min_value=0, max_value=n_t - 1)
        stop = n_t if self.stop_sample is None else check_int(
            "stop_sample", self.stop_sample, min_value=start + 1, max_value=n_t
        )
        return start, stop

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> TimeWindow:
        """Check the window against the epoch length; returns ``self``."""
        X = check_epochs(X)
        self._bounds(X.shape[2])
        self.n_times_in_ = X.shape[2]
        self.n_channels_in_ = X.shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return ``X[:, :, start:stop]``."""
        check_fitted(self)
        X = check_epochs(X, transform=True)
        if X.shape[2] != self.n_times_in_:
            raise InputError(
                f"X has {X.shape[2]} samples per epoch but TimeWindow was fitted with "
                f"{self.n_times_in_}."
            )
        start, stop = self._bounds(X.shape[2])
        return X[:, :, start:stop]
