"""Simulated 7-channel EEG of an expert throwing a ball (seed 000, sections II and III).

Nothing here comes from a library: no maintained package simulates this task, so the
generator is written by hand from textbook EEG phenomenology. Every number lives in
:class:`EEGSimulatorParams`, with its unit in its name.

One trial (online timeline of seed 000, Fig. 3b) is, at 200 Hz,

======== ======== ===================================================================
phase    duration content
======== ======== ===================================================================
fixation 1.0 s    ongoing background only (the "rest" window of the ERD/ERS detector)
mpe      1.0 s    motor planning and execution: mu/beta event-related
                  desynchronisation (ERD) over C3/C4, weaker over P3/P4
flight   0.8 s    ball flight: post-movement beta rebound (ERS); an error-related
                  potential (ErrP) over Fz/Cz/Pz only when the thrower saw a failure
decide   0.65 s   rest while the online system decides
======== ======== ===================================================================

so a trial holds ``round(3.45 * 200) = 690`` samples.

Signal model, per trial and channel (all arrays in volts, amplitudes in the
parameters in microvolts):

* **Aperiodic background**: Gaussian noise with power spectral density
  ``S(f) ∝ (f² + f_knee²)^(-β/2)``, i.e. a ``1/f^β`` law above the knee.
* **Mu/alpha rhythm** (~10 Hz) and **beta rhythm** (~20 Hz): narrow-band Gaussian
  noise with a Gaussian spectral line of the given centre and bandwidth, scaled per
  channel by a topography (alpha strongest over C3/C4/P3/P4 and Pz).
* **Spatial correlation**: each of the three components is drawn independently per
  channel, then mixed by the Cholesky factor of ``R_ij = exp(-d_ij / λ)``, where
  ``d_ij`` is the distance between electrodes on MNE's template montage. Near pairs
  (C3-P3, 6.9 cm) are therefore more correlated than far ones (C3-C4, 13.2 cm).
* **ERD**: during the MPE phase the *power* of the mu and beta rhythms drops by a
  fraction ``depth * weight[channel]`` (smooth raised-cosine ramps).
* **ERS**: after the movement the beta power rises by ``ers_power_gain * weight`` with
  a Gaussian time course (post-movement beta rebound).
* **ErrP**: three Gaussian-shaped components, positive-negative-positive, at fixed
  latencies after flight onset, with per-trial latency jitter and amplitude
  variation, scaled per channel (strongest at Cz).
* **Eye blinks**: the seed removes them by ICA (its section III.D), so its recordings
  had them. A blink is a 0.25 s Gaussian bump (peak 0.12 s after its onset, s.d.
  45 ms, the shape of :mod:`neurocoach.eeg.simulate_seed001`'s) of ``blink_uv`` at the
  frontal pole (midway between Fp1 and Fp2), decaying as ``exp(-d / blink_length_cm)``
  with the distance ``d`` from it: 38 % of it at Fz, 17 % at Cz and 10 % at Pz with the
  default 8 cm (our choice: a blink's field falls off from the eyes over the scalp, and
  these shares are meant to be of the order seen at frontal and central sites, not
  fitted to any recording). Onsets are a Poisson
  process of ``blink_rate_hz`` (15 a minute: a resting rate) in each trial. The default
  person does not blink (``blink_uv = 0``), so every number measured before blinks
  existed stands; :data:`TYPICAL_BLINK_UV` (200 µV) is a typical blinker. Blinks are
  drawn after every other part of a trial, so a trial's brain signals are the same for
  the same seed with and without them.
* ``snr`` scales the task-related signals and leaves the background alone: the ErrP
  amplitudes are multiplied by ``snr`` and the ERD/ERS power changes, taken in
  decibels, are multiplied by ``snr`` (a -50 % ERD, -3 dB, becomes -6 dB = -75 % at
  ``snr=2``). ``snr=1`` is the documented person.

References for the chosen magnitudes: Pfurtscheller & Lopes da Silva (1999) for
ERD/ERS depth and the beta rebound; Chavarriaga, Sobolewski & Millán (2014) and Ferrez
& Millán (2008) for ErrP shape, latencies and amplitude (a few microvolts at Cz);
He et al. (2010) / Donoghue et al. (2020) for aperiodic exponents of 1-2.

Randomness only flows through the :class:`numpy.random.Generator` passed in.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import warnings
from dataclasses import dataclass

import mne
import numpy as np
import scipy.fft
import scipy.signal

from neurocoach._validate import InputError, check_float

__all__ = [
    "SEED000_CHANNELS",
    "SEED000_SFREQ_HZ",
    "PHASES",
    "EEGSimulatorParams",
    "DEFAULT_PARAMS",
    "TYPICAL_BLINK_UV",
    "draw_subject",
    "electrode_positions_m",
    "spatial_correlation",
    "blink_field",
    "blink_waveform",
    "phase_slices",
    "n_times",
    "simulate_trials",
    "trials_to_raw",
    "raw_to_trials",
]

logger = logging.getLogger(__name__)

SEED000_CHANNELS: tuple[str, ...] = ("C3", "C4", "P3", "P4", "Fz", "Cz", "Pz")
"""The seven electrodes of seed 000 (section III.C), in array order."""

SEED000_SFREQ_HZ: float = 200.0
"""Sampling rate of the Nihon Kohden recordings of seed 000, in Hz."""

PHASES: tuple[str, ...] = ("fixation", "mpe", "flight", "decide")
"""Names of the four phases of one trial, in time order."""

_UV = 1e-6  # volts per microvolt


@dataclass(frozen=True)
class EEGSimulatorParams:
    """All parameters of the EEG simulator; every name carries its unit.

    Per-channel tuples follow the order of :attr:`channels`. The defaults describe
    one plausible adult; :func:`draw_subject` perturbs them to make another.
    """

    channels: tuple[str, ...] = SEED000_CHANNELS
    """Channel names, in array order (must exist on :attr:`montage`)."""
    sfreq_hz: float = SEED000_SFREQ_HZ
    """Sampling rate in Hz."""

    # --- timeline ---------------------------------------------------------------
    fixation_s: float = 1.0
    """Fixation-cross phase, seconds (ERD/ERS detector's rest window)."""
    mpe_s: float = 1.0
    """Motor planning and execution phase, seconds (ERD window)."""
    flight_s: float = 0.8
    """Ball flight phase, seconds (ErrP window)."""
    decide_s: float = 0.65
    """Decision/rest phase after the flight, seconds."""

    # --- aperiodic background ------------------------------------------------------
    aperiodic_exponent: float = 1.5
    """Exponent β of the aperiodic power law, PSD ∝ 1/f^β above the knee."""
    aperiodic_knee_hz: float = 1.0
    """Knee frequency in Hz below which the aperiodic PSD flattens."""
    aperiodic_rms_uv: float = 15.0
    """RMS amplitude of the aperiodic background per channel, µV."""

    # --- rhythms -----------------------------------------------------------------------
    mu_freq_hz: float = 10.0
    """Centre frequency of the alpha/mu rhythm, Hz."""
    mu_bandwidth_hz: float = 1.5
    """Standard deviation of the Gaussian spectral line of the mu rhythm, Hz."""
    mu_rms_uv: float = 8.0
    """RMS amplitude of the mu rhythm where its topography weight is 1, µV."""
    mu_weights: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 0.3, 0.6, 1.0)
    """Mu/alpha topography (C3, C4, P3, P4, Fz, Cz, Pz): sensorimotor and posterior."""
    beta_freq_hz: float = 20.0
    """Centre frequency of the beta rhythm, Hz."""
    beta_bandwidth_hz: float = 3.0
    """Standard deviation of the Gaussian spectral line of the beta rhythm, Hz."""
    beta_rms_uv: float = 4.0
    """RMS amplitude of the beta rhythm where its topography weight is 1, µV."""
    beta_weights: tuple[float, ...] = (1.0, 1.0, 0.5, 0.5, 0.4, 0.8, 0.4)
    """Beta topography (C3, C4, P3, P4, Fz, Cz, Pz): strongest over motor cortex."""

    # --- spatial correlation --------------------------------------------------------
    montage: str = "colin27_1020"
    """MNE template montage for electrode positions (``standard_1020`` on MNE < 1.13)."""
    spatial_length_cm: float = 8.0
    """Length constant λ of the correlation ``exp(-distance / λ)``, centimetres."""

    # --- ERD / ERS -------------------------------------------------------------------
    erd_mu_depth: float = 0.5
    """Fractional drop of mu power during MPE where the ERD weight is 1 (0.5 = -50 %)."""
    erd_beta_depth: float = 0.4
    """Fractional drop of beta power during MPE where the ERD weight is 1."""
    erd_depth_sd: float = 0.1
    """Trial-to-trial standard deviation of the depths (absolute fraction)."""
    erd_weights: tuple[float, ...] = (1.0, 0.8, 0.5, 0.4, 0.1, 0.4, 0.2)
    """ERD/ERS topography (C3, C4, P3, P4, Fz, Cz, Pz); right-hand throw: C3 > C4."""
    erd_ramp_s: float = 0.2
    """Raised-cosine ramp of the ERD at MPE onset (in) and MPE end (out), seconds."""
    ers_power_gain: float = 0.6
    """Fractional rise of beta power at the rebound peak where the weight is 1."""
    ers_latency_s: float = 0.5
    """Peak of the post-movement beta rebound after MPE end (= flight onset), s."""
    ers_width_s: float = 0.2
    """Standard deviation of the Gaussian time course of the rebound, seconds."""

    # --- ErrP ----------------------------------------------------------------------------
    errp_latencies_s: tuple[float, float, float] = (0.25, 0.35, 0.50)
    """Peak latencies after flight onset of the positive, negative, positive peaks, s."""
    errp_amplitudes_uv: tuple[float, float, float] = (4.0, -7.0, 8.0)
    """Peak amplitudes at Cz (weight 1) of the three components, µV (signed).

    Mid-range of published error-minus-correct difference waves at fronto-central
    sites, a few to about 10 µV (Ferrez & Millán 2008, IEEE TBME 55(3); Chavarriaga,
    Sobolewski & Millán 2014, Front. Neurosci. 8:208)."""
    errp_widths_s: tuple[float, float, float] = (0.05, 0.06, 0.10)
    """Standard deviations of the Gaussian components, seconds (the late positivity is
    the broadest, as in the same sources)."""
    errp_weights: tuple[float, ...] = (0.4, 0.4, 0.3, 0.3, 0.7, 1.0, 0.6)
    """ErrP topography (C3, C4, P3, P4, Fz, Cz, Pz): fronto-central midline, max Cz."""
    errp_jitter_s: float = 0.03
    """Standard deviation of the per-trial latency shift of the whole ErrP, seconds."""
    errp_amplitude_cv: float = 0.3
    """Coefficient of variation of the per-trial ErrP amplitude (lognormal scale)."""

    # --- eye blinks -----------------------------------------------------------------------
    blink_uv: float = 0.0
    """Blink peak at the frontal pole (midway between Fp1 and Fp2), µV; 0 (the default
    person) for none; :data:`TYPICAL_BLINK_UV` for a typical blinker."""
    blink_rate_hz: float = 0.25
    """Poisson rate of blink onsets, 1/s (15 a minute)."""
    blink_length_cm: float = 8.0
    """Decay length of the blink field from the frontal pole, cm."""

    # --- overall -------------------------------------------------------------------------
    snr: float = 1.0
    """Task-signal knob: ErrP amplitudes x ``snr``, ERD/ERS power changes in dB x ``snr``."""

    def __post_init__(self) -> None:
        n_ch = len(self.channels)
        if n_ch < 1 or len(set(self.channels)) != n_ch:
            raise InputError(f"channels must be distinct names; got {self.channels!r}.")
        for name in ("mu_weights", "beta_weights", "erd_weights", "errp_weights"):
            value = getattr(self, name)
            if len(value) != n_ch:
                raise InputError(
                    f"{name} must have one weight per channel ({n_ch}); got {len(value)}."
                )
            for w in value:
                check_float(name, w, min_value=0.0)
        for name in ("errp_latencies_s", "errp_amplitudes_uv", "errp_widths_s"):
            if len(getattr(self, name)) != 3:
                raise InputError(f"{name} must have 3 entries; got {getattr(self, name)!r}.")
        check_float("sfreq_hz", self.sfreq_hz, min_value=1.0)
        for name in ("fixation_s", "mpe_s", "flight_s", "decide_s"):
            check_float(name, getattr(self, name), min_value=0.0, min_inclusive=False)
        check_float("aperiodic_exponent", self.aperiodic_exponent, min_value=0.0, max_value=4.0)
        check_float("aperiodic_knee_hz", self.aperiodic_knee_hz, min_value=0.0)
        for name in ("aperiodic_rms_uv", "mu_rms_uv", "beta_rms_uv"):
            check_float(name, getattr(self, name), min_value=0.0)
        nyq = self.sfreq_hz / 2.0
        for name in ("mu_freq_hz", "beta_freq_hz"):
            check_float(name, getattr(self, name), min_value=0.0, max_value=nyq,
                        min_inclusive=False, max_inclusive=False)
        for name in ("mu_bandwidth_hz", "beta_bandwidth_hz"):
            check_float(name, getattr(self, name), min_value=0.0, min_inclusive=False)
        check_float("spatial_length_cm", self.spatial_length_cm, min_value=0.0,
                    min_inclusive=False)
        for name in ("erd_mu_depth", "erd_beta_depth"):
            check_float(name, getattr(self, name), min_value=0.0, max_value=1.0)
        check_float("erd_depth_sd", self.erd_depth_sd, min_value=0.0)
        check_float("erd_ramp_s", self.erd_ramp_s, min_value=0.0)
        check_float("ers_power_gain", self.ers_power_gain, min_value=0.0)
        check_float("ers_width_s", self.ers_width_s, min_value=0.0, min_inclusive=False)
        for w in self.errp_widths_s:
            check_float("errp_widths_s", w, min_value=0.0, min_inclusive=False)
        check_float("errp_jitter_s", self.errp_jitter_s, min_value=0.0)
        check_float("errp_amplitude_cv", self.errp_amplitude_cv, min_value=0.0)
        check_float("snr", self.snr, min_value=0.0, min_inclusive=False)
        check_float("blink_uv", self.blink_uv, min_value=0.0)
        check_float("blink_rate_hz", self.blink_rate_hz, min_value=0.0, max_value=5.0)
        check_float("blink_length_cm", self.blink_length_cm, min_value=0.0,
                    min_inclusive=False)

    @property
    def duration_s(self) -> float:
        """Total duration of one trial in seconds."""
        return self.fixation_s + self.mpe_s + self.flight_s + self.decide_s

    @property
    def n_times(self) -> int:
        """Number of samples in one trial."""
        return n_times(self)


DEFAULT_PARAMS = EEGSimulatorParams()
"""The default simulated person."""

TYPICAL_BLINK_UV: float = 200.0
"""A typical blink's peak at the frontal pole, µV (``EEGSimulatorParams.blink_uv``)."""


def _boundaries(params: EEGSimulatorParams) -> np.ndarray:
    durations = np.array([params.fixation_s, params.mpe_s, params.flight_s, params.decide_s])
    edges = np.round(np.concatenate([[0.0], np.cumsum(durations)]) * params.sfreq_hz)
    return edges.astype(int)


def phase_slices(params: EEGSimulatorParams = DEFAULT_PARAMS) -> dict[str, slice]:
    """Sample ranges of the four phases of one trial.

    Parameters
    ----------
    params : EEGSimulatorParams
        Simulator parameters (durations and sampling rate).

    Returns
    -------
    dict of str to slice
        Keys ``'fixation'``, ``'mpe'``, ``'flight'``, ``'decide'``; each value indexes
        the time axis of a trial array. With the defaults: 0-200, 200-400, 400-560,
        560-690.
    """
    edges = _boundaries(params)
    return {name: slice(int(edges[i]), int(edges[i + 1])) for i, name in enumerate(PHASES)}


def n_times(params: EEGSimulatorParams = DEFAULT_PARAMS) -> int:
    """Number of samples of one trial (690 with the defaults)."""
    return int(_boundaries(params)[-1])


# ---------------------------------------------------------------------------------------
# spatial structure
# ---------------------------------------------------------------------------------------


def _montage_name(name: str) -> str:
    builtin = mne.channels.get_builtin_montages()
    if name in builtin:
        return name
    if name == "colin27_1020":  # MNE < 1.13 knows the same template as standard_1020
        return "standard_1020"
    raise InputError(f"montage must be an MNE built-in montage; got {name!r}.")


def _make_montage(name: str) -> mne.channels.DigMontage:
    with warnings.catch_warnings():
        # MNE 1.13 deprecates the old 'standard_*' names; the default avoids them.
        warnings.filterwarnings("ignore", message=".*Montage name.*deprecated.*")
        return mne.channels.make_standard_montage(_montage_name(name))


@functools.lru_cache(maxsize=16)
def _positions_cached(channels: tuple[str, ...], montage: str) -> np.ndarray:
    ch_pos = _make_montage(montage).get_positions()["ch_pos"]
    missing = [c for c in channels if c not in ch_pos]
    if missing:
        raise InputError(f"channels {missing!r} are not on montage {montage!r}.")
    return np.array([ch_pos[c] for c in channels], dtype=float)


def electrode_positions_m(params: EEGSimulatorParams = DEFAULT_PARAMS) -> np.ndarray:
    """Electrode positions on the template head.

    Returns
    -------
    ndarray, shape (n_channels, 3)
        Cartesian positions in metres (MNE head coordinates).
    """
    return _positions_cached(tuple(params.channels), params.montage).copy()


@functools.lru_cache(maxsize=16)
def _mixing_cached(channels: tuple[str, ...], montage: str, length_cm: float) -> np.ndarray:
    pos = _positions_cached(channels, montage)
    dist_cm = 100.0 * np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=-1)
    corr = np.exp(-dist_cm / length_cm)  # Laplacian kernel: positive definite
    return np.linalg.cholesky(corr)


@functools.lru_cache(maxsize=16)
def _blink_field_cached(channels: tuple[str, ...], montage: str, length_cm: float
                        ) -> np.ndarray:
    ch_pos = _make_montage(montage).get_positions()["ch_pos"]
    pole = (np.asarray(ch_pos["Fp1"]) + np.asarray(ch_pos["Fp2"])) / 2.0
    dist_cm = 100.0 * np.linalg.norm(_positions_cached(channels, montage) - pole, axis=1)
    return np.exp(-dist_cm / length_cm)


def blink_field(params: EEGSimulatorParams = DEFAULT_PARAMS) -> np.ndarray:
    """Share of a blink's frontal-pole amplitude at each channel, shape (n_channels,).

    ``exp(-d / blink_length_cm)`` with ``d`` the distance (cm) from the point midway
    between Fp1 and Fp2 on the template montage.
    """
    return _blink_field_cached(tuple(params.channels), params.montage,
                               params.blink_length_cm).copy()


#: A blink's time course at 1 (peak), sampled by :func:`blink_waveform`: a Gaussian bump
#: peaking 0.12 s after onset with s.d. 45 ms, over 0.25 s.
_BLINK_PEAK_S, _BLINK_SD_S, _BLINK_SPAN_S = 0.12, 0.045, 0.25


def blink_waveform(sfreq_hz: float) -> np.ndarray:
    """One blink's time course, peak 1, shape (round(0.25 * sfreq_hz),)."""
    t = np.arange(int(round(_BLINK_SPAN_S * sfreq_hz))) / sfreq_hz
    return np.exp(-0.5 * ((t - _BLINK_PEAK_S) / _BLINK_SD_S) ** 2)


def spatial_correlation(params: EEGSimulatorParams = DEFAULT_PARAMS) -> np.ndarray:
    """Correlation matrix imposed on each background component.

    Returns
    -------
    ndarray, shape (n_channels, n_channels)
        ``exp(-d_ij / spatial_length_cm)`` with ``d_ij`` the inter-electrode distance
        in cm (unit diagonal).
    """
    chol = _mixing_cached(tuple(params.channels), params.montage, params.spatial_length_cm)
    return chol @ chol.T


# ---------------------------------------------------------------------------------------
# subjects
# ---------------------------------------------------------------------------------------


def draw_subject(
    rng: np.random.Generator,
    params: EEGSimulatorParams = DEFAULT_PARAMS,
    *,
    amplitude_sd: float = 0.2,
    latency_sd_s: float = 0.03,
    mu_freq_sd_hz: float = 1.0,
) -> EEGSimulatorParams:
    """Draw one simulated person around ``params``.

    Amplitudes (background, rhythms, ERD depths, rebound, ErrP) are multiplied by
    independent lognormal factors ``exp(N(0, amplitude_sd))``; the ErrP latencies are
    shifted together by ``N(0, latency_sd_s)`` seconds; the mu frequency by
    ``N(0, mu_freq_sd_hz)`` Hz (clipped to 8-13 Hz), the beta frequency follows at
    twice the mu shift (clipped to 15-26 Hz); the ErrP latency jitter is multiplied
    by the square root of another lognormal factor.

    Parameters
    ----------
    rng : numpy.random.Generator
        Source of randomness.
    params : EEGSimulatorParams
        The population average.
    amplitude_sd : float
        Standard deviation of the log amplitude factors (dimensionless).
    latency_sd_s : float
        Standard deviation of the common ErrP latency shift, seconds.
    mu_freq_sd_hz : float
        Standard deviation of the mu centre-frequency shift, Hz.

    Returns
    -------
    EEGSimulatorParams
        A new, frozen parameter set.
    """
    _check_rng(rng)
    amplitude_sd = check_float("amplitude_sd", amplitude_sd, min_value=0.0)
    latency_sd_s = check_float("latency_sd_s", latency_sd_s, min_value=0.0)
    mu_freq_sd_hz = check_float("mu_freq_sd_hz", mu_freq_sd_hz, min_value=0.0)
    f = [float(v) for v in np.exp(rng.normal(0.0, amplitude_sd, size=8))]
    shift = float(rng.normal(0.0, latency_sd_s))
    dmu = float(rng.normal(0.0, mu_freq_sd_hz))
    lat = tuple(max(0.05, t + shift) for t in params.errp_latencies_s)
    return dataclasses.replace(
        params,
        aperiodic_rms_uv=params.aperiodic_rms_uv * f[0],
        mu_rms_uv=params.mu_rms_uv * f[1],
        beta_rms_uv=params.beta_rms_uv * f[2],
        erd_mu_depth=float(np.clip(params.erd_mu_depth * f[3], 0.0, 0.95)),
        erd_beta_depth=float(np.clip(params.erd_beta_depth * f[4], 0.0, 0.95)),
        ers_power_gain=params.ers_power_gain * f[5],
        errp_amplitudes_uv=tuple(a * f[6] for a in params.errp_amplitudes_uv),
        errp_latencies_s=lat,
        mu_freq_hz=float(np.clip(params.mu_freq_hz + dmu, 8.0, 13.0)),
        beta_freq_hz=float(np.clip(params.beta_freq_hz + 2.0 * dmu, 15.0, 26.0)),
        errp_jitter_s=params.errp_jitter_s * float(np.sqrt(f[7])),
    )


# ---------------------------------------------------------------------------------------
# generation
# ---------------------------------------------------------------------------------------


def _check_rng(rng: object) -> None:
    if not isinstance(rng, np.random.Generator):
        raise InputError(
            f"rng must be a numpy.random.Generator (numpy.random.default_rng(seed)); "
            f"got {type(rng).__name__}."
        )


def _check_labels(name: str, value: object, n: int | None = None) -> np.ndarray:
    arr = np.asarray(value)
    if arr.ndim != 1:
        raise InputError(f"{name} must be a 1-D array of booleans; got shape {arr.shape}.")
    if arr.dtype != bool:
        if arr.size and not np.isin(arr, (0, 1)).all():
            raise InputError(f"{name} must hold booleans (or 0/1); got values {np.unique(arr)}.")
        arr = arr.astype(bool)
    if n is not None and arr.shape[0] != n:
        raise InputError(f"{name} must have length {n}; got {arr.shape[0]}.")
    return arr


def _coloured_noise(
    rng: np.random.Generator, shape: tuple[int, ...], n_out: int, psd: np.ndarray, n_fft: int
) -> np.ndarray:
    """Gaussian noise of unit expected variance with spectral shape ``psd``.

    ``psd`` is given on ``rfftfreq(n_fft)``; the first ``n_out`` samples of an
    ``n_fft``-long periodic realisation are kept, so the trial does not wrap around.
    """
    psd = psd.copy()
    psd[0] = 0.0
    if n_fft % 2 == 0:
        psd[-1] = 0.0
    total = psd.sum()
    if total <= 0:
        return np.zeros(shape + (n_out,))
    # only bins that carry power are drawn (narrow rhythms need a few dozen)
    keep = np.flatnonzero(psd > psd.max() * 1e-12)
    draws = rng.standard_normal(shape + (keep.size, 2))
    coef = np.zeros(shape + (psd.size,), dtype=complex)
    coef[..., keep] = (draws[..., 0] + 1j * draws[..., 1]) * np.sqrt(psd[keep])
    x = np.fft.irfft(coef, n=n_fft, axis=-1)[..., :n_out]
    # E[x_t^2] = (4 / n_fft^2) * sum(psd) for this construction
    return x * (n_fft / (2.0 * np.sqrt(total)))


def _raised_cosine_envelope(t: np.ndarray, start: float, stop: float, ramp: float) -> np.ndarray:
    """1 between ``start + ramp`` and ``stop``, cosine ramps up and down, else 0."""
    env = np.zeros_like(t)
    if ramp <= 0:
        env[(t >= start) & (t < stop)] = 1.0
        return env
    up = (t >= start) & (t < start + ramp)
    env[up] = 0.5 - 0.5 * np.cos(np.pi * (t[up] - start) / ramp)
    env[(t >= start + ramp) & (t < stop)] = 1.0
    down = (t >= stop) & (t < stop + ramp)
    env[down] = 0.5 + 0.5 * np.cos(np.pi * (t[down] - stop) / ramp)
    return env


def simulate_trials(
    erd: np.ndarray,
    errp: np.ndarray,
    rng: np.random.Generator,
    params: EEGSimulatorParams = DEFAULT_PARAMS,
) -> np.ndarray:
    """Simulate whole trials of the ball-throw task.

    Parameters
    ----------
    erd : array of bool, shape (n_trials,)
        True: the person plans and throws during the MPE phase (ERD, then beta
        rebound). False: no movement, a rest trial (no ERD, no rebound).
    errp : array of bool, shape (n_trials,)
        True: the person saw a failure, an ErrP follows flight onset. It is applied
        whatever ``erd`` says (a rest trial with ``errp=True`` models a perceived
        failure without a visible movement; the offline protocol never asks for it).
    rng : numpy.random.Generator
        The only source of randomness; the same seed gives the same array.
    params : EEGSimulatorParams
        Simulator parameters (one person); see :func:`draw_subject`.

    Returns
    -------
    ndarray, shape (n_trials, n_channels, n_times)
        EEG in volts; ``n_times = 690`` and channels ``SEED000_CHANNELS`` by default.
    """
    _check_rng(rng)
    if not isinstance(params, EEGSimulatorParams):
        raise InputError(f"params must be an EEGSimulatorParams; got {type(params).__name__}.")
    erd = _check_labels("erd", erd)
    errp = _check_labels("errp", errp, erd.shape[0])
    n = erd.shape[0]
    n_ch = len(params.channels)
    T = n_times(params)
    fs = params.sfreq_hz
    # one second of extra, discarded samples keeps the periodic FFT noise from wrapping
    n_fft = scipy.fft.next_fast_len(T + int(round(fs)), real=True)
    n_fft += n_fft % 2
    freqs = np.fft.rfftfreq(n_fft, d=1.0 / fs)
    chol = _mixing_cached(tuple(params.channels), params.montage, params.spatial_length_cm)

    def mixed(psd: np.ndarray) -> np.ndarray:
        src = _coloured_noise(rng, (n, n_ch), T, psd, n_fft)
        return np.einsum("ij,njt->nit", chol, src)

    # aperiodic background
    psd_ap = (freqs**2 + params.aperiodic_knee_hz**2) ** (-params.aperiodic_exponent / 2.0)
    x = mixed(psd_ap) * (params.aperiodic_rms_uv * _UV)

    # rhythms
    psd_mu = np.exp(-0.5 * ((freqs - params.mu_freq_hz) / params.mu_bandwidth_hz) ** 2)
    psd_beta = np.exp(-0.5 * ((freqs - params.beta_freq_hz) / params.beta_bandwidth_hz) ** 2)
    mu = mixed(psd_mu) * (params.mu_rms_uv * _UV) * np.asarray(params.mu_weights)[:, None]
    beta = (
        mixed(psd_beta) * (params.beta_rms_uv * _UV) * np.asarray(params.beta_weights)[:, None]
    )

    # ERD / ERS power envelopes (movement trials only)
    sl = phase_slices(params)
    t = np.arange(T) / fs
    t_mpe, t_flight = sl["mpe"].start / fs, sl["flight"].start / fs
    erd_env = _raised_cosine_envelope(t, t_mpe, t_flight, params.erd_ramp_s)
    ers_env = np.exp(-0.5 * ((t - t_flight - params.ers_latency_s) / params.ers_width_s) ** 2)
    w_erd = np.asarray(params.erd_weights)
    moving = erd.astype(float)
    d_mu = np.clip(params.erd_mu_depth + params.erd_depth_sd * rng.standard_normal(n), 0, 0.95)
    d_beta = np.clip(
        params.erd_beta_depth + params.erd_depth_sd * rng.standard_normal(n), 0, 0.95
    )
    d_mu *= moving
    d_beta *= moving
    drop = w_erd[None, :, None] * erd_env[None, None, :]
    p_mu = np.clip(1.0 - d_mu[:, None, None] * drop, 1e-6, None)
    p_beta = np.clip(1.0 - d_beta[:, None, None] * drop, 1e-6, None)
    p_beta *= 1.0 + (params.ers_power_gain * moving)[:, None, None] * (
        w_erd[None, :, None] * ers_env[None, None, :]
    )
    if params.snr != 1.0:  # power changes in dB scale with snr
        p_mu **= params.snr
        p_beta **= params.snr
    x += mu * np.sqrt(p_mu) + beta * np.sqrt(p_beta)

    # ErrP
    idx = np.flatnonzero(errp)
    if idx.size:
        jitter = params.errp_jitter_s * rng.standard_normal(idx.size)
        cv = params.errp_amplitude_cv
        sig = np.sqrt(np.log1p(cv**2))
        gain = np.exp(sig * rng.standard_normal(idx.size) - 0.5 * sig**2)  # mean 1
        wave = np.zeros((idx.size, T))
        tt = t[None, :] - t_flight - jitter[:, None]
        for lat, amp, width in zip(
            params.errp_latencies_s, params.errp_amplitudes_uv, params.errp_widths_s,
            strict=True,
        ):
            wave += amp * np.exp(-0.5 * ((tt - lat) / width) ** 2)
        wave *= gain[:, None] * (_UV * params.snr)
        x[idx] += np.asarray(params.errp_weights)[None, :, None] * wave[:, None, :]

    # eye blinks, drawn last (see the module notes)
    if params.blink_uv > 0 and params.blink_rate_hz > 0:
        onsets = (rng.random((n, T)) < params.blink_rate_hz / fs).astype(float)
        blinks = scipy.signal.lfilter(blink_waveform(fs), [1.0], onsets, axis=-1)
        x += (blink_field(params) * (params.blink_uv * _UV))[None, :, None] * blinks[:, None, :]

    logger.debug("simulated %d trials (%d moving, %d ErrP)", n, erd.sum(), errp.sum())
    return x


# ---------------------------------------------------------------------------------------
# MNE interchange
# ---------------------------------------------------------------------------------------


def _phase_descriptions(erd: bool, errp: bool) -> tuple[str, str, str, str]:
    return (
        "fixation",
        "mpe/move" if erd else "mpe/rest",
        "flight/error" if errp else "flight/correct",
        "decide",
    )


def trials_to_raw(
    trials: np.ndarray,
    errp: np.ndarray,
    erd: np.ndarray | None = None,
    params: EEGSimulatorParams = DEFAULT_PARAMS,
) -> mne.io.RawArray:
    """Concatenate trials into one continuous recording with phase annotations.

    Parameters
    ----------
    trials : ndarray, shape (n_trials, n_channels, n_times)
        Output of :func:`simulate_trials`, volts.
    errp : array of bool, shape (n_trials,)
        Whether each trial carries an ErrP (perceived failure).
    erd : array of bool, shape (n_trials,), optional
        Whether each trial holds a movement; all True when omitted.
    params : EEGSimulatorParams
        The parameters the trials were simulated with (channels, rate, phases).

    Returns
    -------
    mne.io.RawArray
        EEG channels on ``params.montage``; one annotation per phase and trial with
        onset in seconds, the phase duration, and description ``'fixation'``,
        ``'mpe/move'`` or ``'mpe/rest'``, ``'flight/error'`` or ``'flight/correct'``,
        ``'decide'``. MNE's ``/`` tags let ``'mpe'`` or ``'flight'`` select either.
    """
    trials = np.asarray(trials, dtype=float)
    T = n_times(params)
    n_ch = len(params.channels)
    if trials.ndim != 3 or trials.shape[1:] != (n_ch, T):
        raise InputError(
            f"trials must have shape (n_trials, {n_ch}, {T}); got {trials.shape}."
        )
    n = trials.shape[0]
    errp = _check_labels("errp", errp, n)
    erd = np.ones(n, bool) if erd is None else _check_labels("erd", erd, n)
    info = mne.create_info(list(params.channels), params.sfreq_hz, ch_types="eeg")
    data = np.transpose(trials, (1, 0, 2)).reshape(n_ch, n * T)
    raw = mne.io.RawArray(data, info, verbose="error")
    raw.set_montage(_make_montage(params.montage), verbose="error")
    edges = _boundaries(params)
    starts = edges[:-1] / params.sfreq_hz
    durs = np.diff(edges) / params.sfreq_hz
    onsets, durations, descriptions = [], [], []
    for k in range(n):
        t0 = k * T / params.sfreq_hz
        for start, dur, desc in zip(starts, durs, _phase_descriptions(erd[k], errp[k]),
                                    strict=True):
            onsets.append(t0 + start)
            durations.append(dur)
            descriptions.append(desc)
    raw.set_annotations(mne.Annotations(onsets, durations, descriptions))
    return raw


def raw_to_trials(
    raw: mne.io.BaseRaw, params: EEGSimulatorParams = DEFAULT_PARAMS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Inverse of :func:`trials_to_raw`: cut a recording back into trials.

    Trials start at each ``'fixation'`` annotation; labels come from the ``mpe/*``
    and ``flight/*`` annotations between it and the next ``'fixation'``.

    Parameters
    ----------
    raw : mne.io.BaseRaw
        A recording as made by :func:`trials_to_raw` (volts).
    params : EEGSimulatorParams
        Gives the channels to read and the trial length.

    Returns
    -------
    trials : ndarray, shape (n_trials, n_channels, n_times)
        Volts.
    erd : ndarray of bool, shape (n_trials,)
    errp : ndarray of bool, shape (n_trials,)
    """
    T = n_times(params)
    data = raw.get_data(picks=list(params.channels))
    ann = raw.annotations
    onsets = np.asarray(ann.onset, dtype=float)
    desc = np.asarray(ann.description)
    order = np.argsort(onsets, kind="stable")
    onsets, desc = onsets[order], desc[order]
    fix = np.flatnonzero(desc == "fixation")
    starts = raw.time_as_index(onsets[fix], use_rounding=True, origin=ann.orig_time)
    if fix.size and starts.max() + T > data.shape[1]:
        raise InputError("raw ends before the last annotated trial is complete.")
    # annotations that belong to trial k: from its fixation up to the next fixation
    bounds = np.append(fix, desc.size)
    erd = np.zeros(fix.size, bool)
    errp = np.zeros(fix.size, bool)
    for k in range(fix.size):
        inside = desc[bounds[k] : bounds[k + 1]]
        erd[k] = "mpe/move" in inside
        errp[k] = "flight/error" in inside
    idx = starts[:, None] + np.arange(T)[None, :]
    trials = np.transpose(data[:, idx], (1, 0, 2))
    return trials, erd, errp
