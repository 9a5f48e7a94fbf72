"""Filters and resampling as transformers over epochs, causal or zero-phase.

* :class:`Bandpass`: Butterworth or Chebyshev type I band-pass (second-order sections).
  Seed 001's 0.5-10 Hz band (section II.A) states no filter type; we use an order-4
  Butterworth (maximally flat pass band, so the ErrP's shape is not rippled), -3 dB
  at the edges. ``causal=True`` is a forward pass, as an amplifier or an online system
  filters; ``causal=False`` runs it forward and backward (zero phase, squared
  magnitude, offline only).
* :class:`Notch`: a second-order IIR notch (:func:`scipy.signal.iirnotch`) at the
  mains frequency and, optionally, its harmonics below Nyquist.
* :class:`Resample`: polyphase resampling (:func:`scipy.signal.resample_poly`, its
  built-in anti-aliasing FIR), or plain decimation by an integer factor
  (``method='decimate'``, no anti-aliasing: what seed 001 does after its 10 Hz
  low-pass when it "subsamples to 64 Hz").

Raw-level equivalents: :func:`notch_raw` and :func:`bandpass_raw` call MNE's filters,
:func:`resample_raw` MNE's resampler.

All take epochs ``(n_epochs, n_channels, n_times)`` in volts and keep that shape
(Resample changes ``n_times``). None learns from data: ``fit`` only designs.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from fractions import Fraction

import mne
import numpy as np
import scipy.signal
from sklearn.base import BaseEstimator, TransformerMixin

from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.eeg.preprocess import apply_sos, check_epochs, fitted_epochs

__all__ = [
    "SEED001_BAND_HZ",
    "bandpass_sos",
    "notch_sos",
    "Bandpass",
    "Notch",
    "Resample",
    "notch_raw",
    "bandpass_raw",
    "resample_raw",
]

logger = logging.getLogger(__name__)

SEED001_BAND_HZ: tuple[float, float] = (0.5, 10.0)
"""Seed 001's pass band (section II.A), Hz."""


def bandpass_sos(l_freq_hz: float, h_freq_hz: float, sfreq_hz: float, *,
                 kind: str = "butter", order: int = 4, ripple_db: float = 0.5) -> np.ndarray:
    """Design a band-pass as second-order sections.

    Parameters
    ----------
    l_freq_hz, h_freq_hz : float
        Band edges, Hz (-3 dB for Butterworth, -``ripple_db`` dB for Chebyshev I).
    sfreq_hz : float
        Sampling rate, Hz.
    kind : {'butter', 'cheby1'}
        Filter family.
    order : int
        Prototype order; the band-pass has ``2 * order`` poles.
    ripple_db : float
        Pass-band ripple of a Chebyshev type I filter, dB.

    Returns
    -------
    ndarray, shape (order, 6)
    """
    check_option("kind", kind, ("butter", "cheby1"))
    sfreq_hz = check_float("sfreq_hz", sfreq_hz, min_value=0.0, min_inclusive=False)
    nyq = sfreq_hz / 2
    lo = check_float("l_freq_hz", l_freq_hz, min_value=0.0, max_value=nyq,
                     min_inclusive=False, max_inclusive=False)
    hi = check_float("h_freq_hz", h_freq_hz, min_value=lo, max_value=nyq,
                     min_inclusive=False, max_inclusive=False)
    order = check_int("order", order, min_value=1, max_value=20)
    if kind == "butter":
        return scipy.signal.butter(order, [lo, hi], btype="bandpass", fs=sfreq_hz,
                                   output="sos")
    ripple_db = check_float("ripple_db", ripple_db, min_value=0.0, min_inclusive=False)
    return scipy.signal.cheby1(order, ripple_db, [lo, hi], btype="bandpass", fs=sfreq_hz,
                               output="sos")


def notch_sos(freqs_hz: Sequence[float], sfreq_hz: float, quality: float = 30.0
              ) -> np.ndarray:
    """Cascade of :func:`scipy.signal.iirnotch` notches, one section per frequency."""
    quality = check_float("quality", quality, min_value=0.0, min_inclusive=False)
    sections = []
    for f in freqs_hz:
        f = check_float("notch frequency", f, min_value=0.0, max_value=sfreq_hz / 2,
                        min_inclusive=False, max_inclusive=False)
        b, a = scipy.signal.iirnotch(f, quality, fs=sfreq_hz)
        sections.append(np.r_[b, a])
    if not sections:
        raise InputError("notch needs at least one frequency below Nyquist.")
    return np.asarray(sections)


def _padlen(sos: np.ndarray) -> int:
    return 3 * (2 * sos.shape[0] + 1)


class _SOSFilter(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    def _design(self) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def fit(self, X: np.ndarray, y: np.ndarray | None = None):
        """Design the filter (the data only fixes the channel count); returns ``self``."""
        check_option("causal", self.causal, (True, False))
        X = check_epochs(X)
        self.sos_ = self._design()
        self.n_channels_in_ = X.shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Filter along time; shape unchanged, volts."""
        X = fitted_epochs(self, X)
        if not self.causal and X.shape[2] <= _padlen(self.sos_):
            raise InputError(f"zero-phase filtering needs more than {_padlen(self.sos_)} "
                             f"samples per epoch; got {X.shape[2]}.")
        if not X.flags.writeable:  # scipy's sosfilt needs writeable buffers
            X = X.copy()
        return apply_sos(np.array(self.sos_), X, causal=self.causal, initial_state="step")


class Bandpass(_SOSFilter, auto_wrap_output_keys=None):
    """Band-pass of every channel of every epoch.

    Parameters
    ----------
    l_freq_hz, h_freq_hz : float
        Band edges, Hz (default 0.5-10 Hz, seed 001).
    sfreq_hz : float
        Sampling rate, Hz (default 256).
    kind : {'butter', 'cheby1'}
        Filter family (default Butterworth; seed 001 states none).
    order : int
        Prototype order (default 4).
    ripple_db : float
        Chebyshev pass-band ripple, dB.
    causal : bool
        True (default): one forward pass with the steady-state start of
        :func:`~neurocoach.eeg.preprocess.apply_sos`. False: zero phase.

    Attributes
    ----------
    sos_ : ndarray, shape (order, 6)
    n_channels_in_ : int
    """

    def __init__(self, l_freq_hz: float = 0.5, h_freq_hz: float = 10.0,
                 sfreq_hz: float = 256.0, kind: str = "butter", order: int = 4,
                 ripple_db: float = 0.5, causal: bool = True) -> None:
        self.l_freq_hz = l_freq_hz
        self.h_freq_hz = h_freq_hz
        self.sfreq_hz = sfreq_hz
        self.kind = kind
        self.order = order
        self.ripple_db = ripple_db
        self.causal = causal

    def _design(self) -> np.ndarray:
        return bandpass_sos(self.l_freq_hz, self.h_freq_hz, self.sfreq_hz, kind=self.kind,
                            order=self.order, ripple_db=self.ripple_db)


class Notch(_SOSFilter, auto_wrap_output_keys=None):
    """IIR notch at the mains frequency and its harmonics below Nyquist.

    Parameters
    ----------
    line_freq_hz : float
        Mains frequency (default 50 Hz).
    sfreq_hz : float
        Sampling rate, Hz.
    harmonics : bool
        Also notch 2f, 3f, ... below Nyquist.
    quality : float
        Quality factor ``f / bandwidth(-3 dB)`` (default 30: 1.7 Hz wide at 50 Hz).
    causal : bool
        Forward pass (True) or zero phase (False).
    """

    def __init__(self, line_freq_hz: float = 50.0, sfreq_hz: float = 256.0,
                 harmonics: bool = True, quality: float = 30.0, causal: bool = True) -> None:
        self.line_freq_hz = line_freq_hz
        self.sfreq_hz = sfreq_hz
        self.harmonics = harmonics
        self.quality = quality
        self.causal = causal

    def _design(self) -> np.ndarray:
        f0 = check_float("line_freq_hz", self.line_freq_hz, min_value=0.0,
                         max_value=self.sfreq_hz / 2, min_inclusive=False,
                         max_inclusive=False)
        freqs = [f0]
        if self.harmonics:
            freqs = list(np.arange(f0, self.sfreq_hz / 2 - 1e-9, f0))
        return notch_sos(freqs, self.sfreq_hz, self.quality)


class Resample(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Change the sampling rate of epochs.

    Parameters
    ----------
    sfreq_in_hz, sfreq_out_hz : float
        Input and output rates, Hz (default 256 -> 64, seed 001).
    method : {'poly', 'decimate'}
        ``'poly'``: :func:`scipy.signal.resample_poly` (anti-aliasing FIR, zero phase
        within the epoch). ``'decimate'``: keep every ``sfreq_in/sfreq_out``-th sample
        (integer ratio only, no filtering; the caller has low-passed already).

    Attributes
    ----------
    up_, down_ : int
        The rational ratio ``sfreq_out / sfreq_in = up_ / down_``.
    """

    def __init__(self, sfreq_in_hz: float = 256.0, sfreq_out_hz: float = 64.0,
                 method: str = "decimate") -> None:
        self.sfreq_in_hz = sfreq_in_hz
        self.sfreq_out_hz = sfreq_out_hz
        self.method = method

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> Resample:
        """Validate the rates; returns ``self``."""
        check_option("method", self.method, ("poly", "decimate"))
        fin = check_float("sfreq_in_hz", self.sfreq_in_hz, min_value=0.0, min_inclusive=False)
        fout = check_float("sfreq_out_hz", self.sfreq_out_hz, min_value=0.0,
                           min_inclusive=False)
        ratio = Fraction(fout / fin).limit_denominator(1000)
        if abs(float(ratio) - fout / fin) > 1e-9:
            raise InputError(f"sfreq_out_hz / sfreq_in_hz = {fout / fin} is not a simple "
                             "ratio; choose rates with a ratio p/q, q <= 1000.")
        if self.method == "decimate" and ratio.numerator != 1:
            raise InputError(f"method='decimate' needs sfreq_in/sfreq_out to be an integer; "
                             f"got {fin}/{fout}. Use method='poly'.")
        X = check_epochs(X)
        self.up_, self.down_ = ratio.numerator, ratio.denominator
        self.n_channels_in_ = X.shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return epochs at ``sfreq_out_hz``."""
        X = fitted_epochs(self, X)
        if self.method == "decimate":
            return X[:, :, :: self.down_].copy()
        return scipy.signal.resample_poly(X, self.up_, self.down_, axis=-1)


# ---------------------------------------------------------------------------------------
# Raw-level steps (MNE)
# ---------------------------------------------------------------------------------------


def notch_raw(raw: mne.io.BaseRaw, line_freq_hz: float | None = None) -> mne.io.BaseRaw:
    """Notch the mains and its harmonics below Nyquist (MNE's FIR notch, zero phase).

    ``line_freq_hz`` defaults to ``raw.info['line_freq']``. Returns a filtered copy.
    """
    f0 = line_freq_hz if line_freq_hz is not None else raw.info.get("line_freq")
    if f0 is None:
        raise InputError("the recording has no info['line_freq']; pass line_freq_hz "
                         "(50 in Europe, 60 in the Americas).")
    freqs = np.arange(f0, raw.info["sfreq"] / 2 - 1e-9, f0)
    return raw.copy().load_data().notch_filter(freqs, picks="all", verbose="error")


def bandpass_raw(raw: mne.io.BaseRaw, l_freq_hz: float, h_freq_hz: float, *,
                 causal: bool = False, order: int = 4) -> mne.io.BaseRaw:
    """Band-pass a recording with MNE's IIR filter (Butterworth of ``order``).

    ``causal=False`` is zero phase (``filtfilt``, offline); ``causal=True`` a forward
    pass (``phase='forward'``), as an amplifier filters online. Returns a copy.
    """
    iir = {"order": order, "ftype": "butter", "output": "sos"}
    return raw.copy().load_data().filter(
        l_freq_hz, h_freq_hz, picks="all", method="iir", iir_params=iir,
        phase="forward" if causal else "zero", verbose="error")


def resample_raw(raw: mne.io.BaseRaw, sfreq_hz: float) -> mne.io.BaseRaw:
    """Resample a recording with MNE (annotations follow). Returns a copy."""
    sfreq_hz = check_float("sfreq_hz", sfreq_hz, min_value=0.0, min_inclusive=False)
    return raw.copy().load_data().resample(sfreq_hz, verbose="error")
