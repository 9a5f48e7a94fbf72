"""Causal filters that keep their state across chunks, and each channel's signal quality.

:class:`StreamingFilter` is a chain of second-order sections run by
:func:`scipy.signal.sosfilt` with its state carried from one chunk to the next, so the
filtered stream equals the same filter run offline over the whole recording
(``scipy.signal.sosfilt``; MNE's ``filter(method="iir", phase="forward")`` with the same
sections). :func:`butter_bandpass_sos` and :func:`notch_sos` make the sections (scipy's
designs). :func:`channel_quality` tells an operator, per channel, whether it gives
signal: the effective rate against the nominal, a flat line, an amplitude out of range,
mains noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.signal

from neurocoach._validate import InputError, check_float, check_int

__all__ = ["ChannelQuality", "StreamingFilter", "butter_bandpass_sos", "channel_quality",
           "notch_sos"]


def butter_bandpass_sos(l_freq_hz: float, h_freq_hz: float, sfreq_hz: float,
                        order: int = 4) -> np.ndarray:
    """Butterworth band-pass sections, shape ``(n_sections, 6)`` (MNE's IIR design)."""
    sfreq_hz = check_float("sfreq_hz", sfreq_hz, min_value=0.0, min_inclusive=False)
    check_float("h_freq_hz", h_freq_hz, min_value=0.0, max_value=sfreq_hz / 2,
                min_inclusive=False, max_inclusive=False)
    check_float("l_freq_hz", l_freq_hz, min_value=0.0, max_value=h_freq_hz,
                min_inclusive=False, max_inclusive=False)
    return scipy.signal.butter(check_int("order", order, min_value=1, max_value=12),
                               [l_freq_hz, h_freq_hz], btype="bandpass", fs=sfreq_hz,
                               output="sos")


def notch_sos(freq_hz: float, sfreq_hz: float, quality: float = 30.0) -> np.ndarray:
    """A causal IIR notch at ``freq_hz`` (scipy's ``iirnotch``) as one section."""
    check_float("freq_hz", freq_hz, min_value=0.0, max_value=sfreq_hz / 2,
                min_inclusive=False, max_inclusive=False)
    b, a = scipy.signal.iirnotch(freq_hz, quality, fs=sfreq_hz)
    return scipy.signal.tf2sos(b, a)


class StreamingFilter:
    """Second-order sections applied to a stream chunk by chunk, state carried over.

    Parameters
    ----------
    sos : ndarray, shape (n_sections, 6)
    n_channels : int

    Examples
    --------
    >>> import numpy as np, scipy.signal
    >>> sos = butter_bandpass_sos(1.0, 10.0, 200.0)
    >>> x = np.random.default_rng(0).normal(size=(3, 1000))
    >>> f = StreamingFilter(sos, 3)
    >>> y = np.concatenate([f.process(x[:, i:i + 7]) for i in range(0, 1000, 7)], axis=1)
    >>> bool(np.allclose(y, scipy.signal.sosfilt(sos, x, axis=1)))
    True
    """

    def __init__(self, sos: np.ndarray, n_channels: int) -> None:
        self.sos = np.atleast_2d(np.asarray(sos, np.float64))
        if self.sos.shape[1] != 6:
            raise InputError(f"sos must have shape (n_sections, 6); got {self.sos.shape}.")
        self.n_channels = check_int("n_channels", n_channels, min_value=1)
        self.reset()

    def reset(self) -> None:
        """Start from rest (zero state), as an offline forward pass does."""
        self._zi = np.zeros((self.sos.shape[0], self.n_channels, 2))

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter the next chunk ``(n_channels, n_samples)``; returns the same shape."""
        x = np.asarray(x, np.float64)
        if x.ndim != 2 or x.shape[0] != self.n_channels:
            raise InputError(f"x must have shape ({self.n_channels}, n); got {x.shape}.")
        if x.shape[1] == 0:
            return x.copy()
        y, self._zi = scipy.signal.sosfilt(self.sos, x, axis=1, zi=self._zi)
        return y


@dataclass(frozen=True)
class ChannelQuality:
    """One channel's signal quality over the last seconds.

    Attributes
    ----------
    name : str
    rms_uv : float
        Root mean square, µV.
    flat : bool
        Almost no variation (RMS below 0.5 µV): a loose or shorted electrode.
    out_of_range : bool
        An absolute value beyond the range (default 500 µV): saturation, movement.
    line_noise : bool
        More power within 1 Hz of the mains (and its first harmonic) than in the rest of
        the spectrum above 1 Hz, per Hz, by a factor of 10.
    """

    name: str
    rms_uv: float
    flat: bool
    out_of_range: bool
    line_noise: bool

    @property
    def flags(self) -> list[str]:
        """The problems found, by name (empty when the channel looks fine)."""
        return [n for n, bad in (("flat", self.flat), ("out of range", self.out_of_range),
                                 ("line noise", self.line_noise)) if bad]


def channel_quality(x_v: np.ndarray, names: list[str], sfreq_hz: float, *,
                    line_freq_hz: float = 50.0, range_uv: float = 500.0
                    ) -> list[ChannelQuality]:
    """Each channel's quality from its last samples ``x_v`` ``(n_channels, n)``, volts."""
    x = np.asarray(x_v, np.float64) * 1e6
    if x.ndim != 2 or x.shape[0] != len(names):
        raise InputError(f"x_v must have shape ({len(names)}, n); got {np.shape(x_v)}.")
    out = []
    n = x.shape[1]
    if n < 8:
        return [ChannelQuality(c, float("nan"), False, False, False) for c in names]
    centred = x - x.mean(axis=1, keepdims=True)
    rms = np.sqrt(np.mean(centred**2, axis=1))
    freqs, psd = scipy.signal.welch(centred, fs=sfreq_hz, nperseg=min(n, int(sfreq_hz)),
                                    axis=1)
    lines = [f for f in (line_freq_hz, 2 * line_freq_hz) if f < sfreq_hz / 2 - 1]
    near = np.zeros(freqs.size, bool)
    for f in lines:
        near |= np.abs(freqs - f) <= 1.0
    rest = (freqs > 1.0) & ~near
    for i, name in enumerate(names):
        line = bool(near.any() and rest.any()
                    and psd[i, near].mean() > 10.0 * max(psd[i, rest].mean(), 1e-30))
        out.append(ChannelQuality(name, float(rms[i]), bool(rms[i] < 0.5),
                                  bool(np.abs(x[i]).max() > range_uv), line))
    return out
