"""Simulated 32-channel EEG of a person watching a robot reach for five baskets (seed 001).

Protocol (seed 001, section II.A): a *run* (the paper's "trial") holds five
*sequences*; each sequence starts with a 5 s countdown and holds 10 *movements*. A
movement shows the robot at its initial position for 1 s, then (the *stimulus*,
time 0) at one of five baskets for 1 s, then it returns. The baskets are, left to
right, ``left2, left1, correct, right1, right2`` (:data:`SEED001_CLASSES`): a large
or small error to the left, the correct basket, a small or large error to the right.
Twelve runs gave the paper about 120 responses per basket.

Signal model (volts; amplitudes in the parameters in microvolts, at weight 1):

* **Background**: the aperiodic ``1/f^β`` noise and the alpha rhythm of
  :mod:`neurocoach.eeg.simulate`, spatially correlated on MNE's template head; the
  alpha topography is posterior (weight ``exp(-d/6 cm)`` from Oz, floor 0.2).
* **Visual evoked response** (every movement, whatever the basket): P1 (0.10 s) and
  N1 (0.17 s) over occipital electrodes.
* **ErrP** (error baskets only): the three components seed 001 describes at Cz
  (section II.C): a sharp positivity near 0.3 s, a wide negativity near 0.4 s (its
  "N3"), a late positivity near 0.6 s, fronto-central (Gaussian around Cz, 6 cm).
  Its amplitude grows with the error's size: ``errp_small_gain`` for a neighbouring
  basket, 1 for an outer one.
* **Lateralised component** (errors only): a centro-parietal potential at
  ``lateral_latency_s`` whose topography is the electrode's left-right coordinate
  (positive over the hemisphere opposite the error's side), scaled by the error's
  size in baskets. This is what lets a decoder tell left from right errors.
* **Lateral eye movement** (section II.B): the eyes follow the robot. A saccade to a
  basket ``k`` steps from the centre puts ``k * eog_uv_per_basket`` on the
  horizontal-EOG topography (difference of two ``exp(-d/λ)`` fields around the left
  and right eye: positive at Fp1/F7/T7 for a leftward look, negative on the right;
  tiny behind the central sulcus). It starts ``eog_latency_s`` after the stimulus
  (per subject, drawn in 0.2-0.3 s; per movement jittered and clipped to 0.2-0.3 s),
  and lasts ``U(eog_min_duration_s, eog_max_duration_s)`` (at most 0.4 s) with
  30 ms raised-cosine edges. The robot's return 1 s later draws the opposite saccade.
* **Blinks**: 0.25 s bumps of ``blink_uv`` on a frontal field, at Poisson times
  (rare inside sequences, since the subjects were asked not to blink there, frequent
  during countdowns). **Muscle bursts**: 20-100 Hz noise of ``muscle_rms_uv`` on one
  temporal side. **Line noise**: 50 Hz (and 100 Hz at a third) with a per-session,
  per-channel amplitude (electrode impedances differ).
* **Subject and session variability**: :func:`draw_subject_seed001` perturbs
  amplitudes, latencies, alpha frequency and the saccade latency; :func:`draw_session`
  adds smaller per-session changes.
* ``snr`` multiplies the task-related brain signals (ErrP and the lateralised
  component) and nothing else: background, evoked response and artifacts stay.

Nothing here is tuned to the seed's classification tables; the magnitudes come from
the same ErrP literature as the seed-000 simulator (Ferrez & Millán 2008;
Chavarriaga et al. 2014) and from seed 001's own description of its waveforms and
artifacts.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass, field

import mne
import numpy as np
import scipy.fft
import scipy.signal

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.eeg.montages import SEED001_CHANNELS, SEED001_SFREQ_HZ
from neurocoach.eeg.simulate import (
    _check_rng,
    _coloured_noise,
    _make_montage,
    _mixing_cached,
    _positions_cached,
)

__all__ = [
    "SEED001_CLASSES",
    "SEED001_CLASS_NAMES",
    "SEED001_EVENT_LABELS",
    "simulate_seed001_transfer",
    "Seed001Params",
    "SEED001_DEFAULT",
    "Seed001Truth",
    "draw_subject_seed001",
    "draw_session",
    "simulate_seed001",
    "seed001_epochs",
]

logger = logging.getLogger(__name__)
_UV = 1e-6

SEED001_CLASSES: tuple[str, ...] = ("left2", "left1", "correct", "right1", "right2")
"""The five baskets from left to right; index = class label 0..4."""
SEED001_CLASS_NAMES: tuple[str, ...] = ("Left-2", "Left-1", "Correct", "Right-1", "Right-2")
"""The seed's names of the five classes (Tables I-II)."""
SEED001_EVENT_LABELS: dict[str, str] = {
    "left2": "error/large/left",
    "left1": "error/small/left",
    "correct": "correct",
    "right1": "error/small/right",
    "right2": "error/large/right",
}
"""Annotation description of each basket. MNE's ``/`` tags select ``'error'``,
``'left'``, ``'large'``, ... across classes; in BIDS this becomes ``trial_type``."""
_OFFSET = {"left2": -2, "left1": -1, "correct": 0, "right1": 1, "right2": 2}


@dataclass(frozen=True)
class Seed001Params:
    """All parameters of the seed-001 simulator; every name carries its unit."""

    channels: tuple[str, ...] = SEED001_CHANNELS
    """Channel names (must lie on :attr:`montage`)."""
    sfreq_hz: float = SEED001_SFREQ_HZ
    """Sampling rate, Hz."""
    montage: str = "colin27_1020"
    """MNE template montage for electrode positions."""

    # --- protocol -------------------------------------------------------------------
    countdown_s: float = 5.0
    """Countdown before each sequence, seconds."""
    initial_s: float = 1.0
    """Robot at its initial position before each stimulus, seconds."""
    final_s: float = 1.0
    """Robot at the basket after each stimulus, seconds."""
    movements_per_sequence: int = 10
    """Movements in one sequence (count)."""
    sequences_per_run: int = 5
    """Sequences in one run (count; the paper's "trial")."""

    # --- background -------------------------------------------------------------------
    aperiodic_exponent: float = 1.5
    """Exponent β of the aperiodic PSD ∝ 1/f^β."""
    aperiodic_knee_hz: float = 1.0
    """Knee below which the aperiodic PSD flattens, Hz."""
    aperiodic_rms_uv: float = 15.0
    """RMS of the aperiodic background per channel, µV."""
    alpha_freq_hz: float = 10.0
    """Alpha peak frequency, Hz."""
    alpha_bandwidth_hz: float = 1.5
    """Standard deviation of the alpha spectral line, Hz."""
    alpha_rms_uv: float = 8.0
    """Alpha RMS at weight 1 (over Oz), µV."""
    spatial_length_cm: float = 8.0
    """Length constant of the background correlation ``exp(-d/λ)``, cm."""

    # --- evoked and error-related potentials -------------------------------------
    vep_latencies_s: tuple[float, float] = (0.10, 0.17)
    """Latencies of the visual P1 and N1 after the stimulus, s."""
    vep_amplitudes_uv: tuple[float, float] = (3.0, -4.0)
    """Amplitudes of P1 and N1 over the occipital pole, µV."""
    vep_widths_s: tuple[float, float] = (0.025, 0.03)
    """Standard deviations of the Gaussian P1 and N1, s."""
    errp_latencies_s: tuple[float, float, float] = (0.30, 0.40, 0.60)
    """Peaks of the positivity, negativity (N3) and late positivity after the stimulus, s."""
    errp_amplitudes_uv: tuple[float, float, float] = (4.0, -6.0, 5.0)
    """Signed peak amplitudes at Cz (weight 1) for a large error, µV."""
    errp_widths_s: tuple[float, float, float] = (0.03, 0.06, 0.09)
    """Standard deviations of the three Gaussian components, s (the positivity is sharp,
    the negativity wide)."""
    errp_small_gain: float = 0.6
    """ErrP amplitude of a small (neighbouring-basket) error relative to a large one."""
    errp_jitter_s: float = 0.03
    """Per-movement latency jitter of the ErrP and lateral component, s."""
    errp_amplitude_cv: float = 0.3
    """Coefficient of variation of the per-movement ErrP amplitude."""
    lateral_uv: float = 1.5
    """Lateralised component per basket of error size, at the most lateral weight, µV."""
    lateral_latency_s: float = 0.45
    """Peak latency of the lateralised component, s."""
    lateral_width_s: float = 0.08
    """Standard deviation of the lateralised component's Gaussian time course, s."""

    # --- eye movements, blinks, muscle, line ------------------------------------------
    eog_uv_per_basket: float = 25.0
    """Horizontal-EOG step per basket of gaze shift, at the largest weight (Fp1/F7), µV."""
    eog_latency_s: float = 0.25
    """Mean saccade onset after the stimulus for this person, s (seed: 0.2-0.3 s)."""
    eog_latency_sd_s: float = 0.02
    """Per-movement jitter of the saccade onset (clipped to 0.2-0.3 s), s."""
    eog_min_duration_s: float = 0.15
    """Shortest artifact duration, s."""
    eog_max_duration_s: float = 0.4
    """Longest artifact duration, s (seed: "lasts a maximum of 0.4 seconds")."""
    eog_length_cm: float = 5.0
    """Decay length of the EOG field from each eye, cm."""
    blink_uv: float = 100.0
    """Blink peak at the frontal pole, µV."""
    blink_rate_sequence_hz: float = 0.03
    """Blink rate inside sequences, 1/s (subjects were asked not to blink)."""
    blink_rate_countdown_hz: float = 0.4
    """Blink rate during countdowns, 1/s."""
    muscle_rms_uv: float = 10.0
    """RMS of a muscle burst at its temporal electrode, µV."""
    muscle_rate_hz: float = 0.02
    """Muscle bursts per second."""
    line_freq_hz: float = 50.0
    """Mains frequency, Hz (seed 001 was recorded in Spain)."""
    line_uv: float = 3.0
    """Median per-channel amplitude of the mains sine, µV."""

    # --- knob ---------------------------------------------------------------------------
    snr: float = 1.0
    """Multiplies the ErrP and the lateralised component (the task signals) only."""

    def __post_init__(self) -> None:
        if len(self.channels) < 2 or len(set(self.channels)) != len(self.channels):
            raise InputError(f"channels must be distinct names; got {self.channels!r}.")
        check_float("sfreq_hz", self.sfreq_hz, min_value=2 * 100.0 + 1)
        for name in ("countdown_s", "initial_s", "final_s"):
            check_float(name, getattr(self, name), min_value=0.0, min_inclusive=False)
        check_int("movements_per_sequence", self.movements_per_sequence, min_value=1)
        check_int("sequences_per_run", self.sequences_per_run, min_value=1)
        for name in ("aperiodic_rms_uv", "alpha_rms_uv", "lateral_uv", "eog_uv_per_basket",
                     "blink_uv", "muscle_rms_uv", "line_uv", "blink_rate_sequence_hz",
                     "blink_rate_countdown_hz", "muscle_rate_hz", "errp_jitter_s",
                     "errp_amplitude_cv", "eog_latency_sd_s"):
            check_float(name, getattr(self, name), min_value=0.0)
        check_float("errp_small_gain", self.errp_small_gain, min_value=0.0)
        check_float("eog_latency_s", self.eog_latency_s, min_value=0.2, max_value=0.3)
        check_float("eog_min_duration_s", self.eog_min_duration_s, min_value=0.06)
        check_float("eog_max_duration_s", self.eog_max_duration_s,
                    min_value=self.eog_min_duration_s, max_value=0.4)
        if self.final_s < 0.3 + self.eog_max_duration_s:
            raise InputError("final_s must leave room for the eye movement (>= 0.7 s).")
        for name in ("errp_latencies_s", "errp_amplitudes_uv", "errp_widths_s"):
            if len(getattr(self, name)) != 3:
                raise InputError(f"{name} must have 3 entries; got {getattr(self, name)!r}.")
        check_float("snr", self.snr, min_value=0.0, min_inclusive=False)
        check_float("line_freq_hz", self.line_freq_hz, min_value=0.0,
                    max_value=self.sfreq_hz / 2, min_inclusive=False, max_inclusive=False)

    @property
    def movement_s(self) -> float:
        """Duration of one movement (initial + final position), seconds."""
        return self.initial_s + self.final_s

    @property
    def run_s(self) -> float:
        """Duration of one run, seconds."""
        return self.sequences_per_run * (
            self.countdown_s + self.movements_per_sequence * self.movement_s)

    @property
    def movements_per_run(self) -> int:
        """Movements in one run."""
        return self.sequences_per_run * self.movements_per_sequence


SEED001_DEFAULT = Seed001Params()
"""The default simulated participant."""


@dataclass
class Seed001Truth:
    """Ground truth of one simulated recording (what the annotations do not say).

    Attributes
    ----------
    stimulus_s : ndarray, shape (n_movements,)
        Stimulus times from the recording's start, s.
    labels : ndarray of int, shape (n_movements,)
        Class index into :data:`SEED001_CLASSES`.
    saccade_onset_s, saccade_duration_s : ndarray, shape (n_movements,)
        Eye-movement artifact after each stimulus (onset relative to the stimulus).
    blink_s, muscle_s : ndarray
        Times of blinks and of muscle-burst onsets from the recording's start, s.
    """

    stimulus_s: np.ndarray
    labels: np.ndarray
    saccade_onset_s: np.ndarray
    saccade_duration_s: np.ndarray
    blink_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    muscle_s: np.ndarray = field(default_factory=lambda: np.zeros(0))


# ---------------------------------------------------------------------------------------
# people and sessions
# ---------------------------------------------------------------------------------------


def _lognormal(rng: np.random.Generator, sd: float, size: int) -> list[float]:
    return [float(v) for v in np.exp(rng.normal(0.0, sd, size=size))]


def draw_subject_seed001(
    rng: np.random.Generator, params: Seed001Params = SEED001_DEFAULT, *,
    amplitude_sd: float = 0.2, latency_sd_s: float = 0.03,
) -> Seed001Params:
    """Draw one simulated participant around ``params``.

    Background, alpha, ErrP, lateral and EOG amplitudes get independent lognormal
    factors ``exp(N(0, amplitude_sd))``; ErrP latencies shift together by
    ``N(0, latency_sd_s)``; the alpha frequency by ``N(0, 1 Hz)`` (8-13 Hz); the
    saccade latency is drawn uniformly in 0.2-0.3 s.
    """
    _check_rng(rng)
    amplitude_sd = check_float("amplitude_sd", amplitude_sd, min_value=0.0)
    latency_sd_s = check_float("latency_sd_s", latency_sd_s, min_value=0.0)
    f = _lognormal(rng, amplitude_sd, 6)
    shift = float(rng.normal(0.0, latency_sd_s))
    return dataclasses.replace(
        params,
        aperiodic_rms_uv=params.aperiodic_rms_uv * f[0],
        alpha_rms_uv=params.alpha_rms_uv * f[1],
        errp_amplitudes_uv=tuple(a * f[2] for a in params.errp_amplitudes_uv),
        lateral_uv=params.lateral_uv * f[3],
        eog_uv_per_basket=params.eog_uv_per_basket * f[4],
        blink_uv=params.blink_uv * f[5],
        errp_latencies_s=tuple(max(0.1, t + shift) for t in params.errp_latencies_s),
        lateral_latency_s=max(0.1, params.lateral_latency_s + shift),
        alpha_freq_hz=float(np.clip(params.alpha_freq_hz + rng.normal(0.0, 1.0), 8, 13)),
        eog_latency_s=float(rng.uniform(0.2, 0.3)),
    )


def draw_session(rng: np.random.Generator, params: Seed001Params, *,
                 amplitude_sd: float = 0.1, latency_sd_s: float = 0.01) -> Seed001Params:
    """One recording session of a participant: smaller changes than between people.

    Works for :class:`Seed001Params` and for the seed-000
    :class:`~neurocoach.eeg.simulate.EEGSimulatorParams` alike (for the latter via
    :func:`neurocoach.eeg.simulate.draw_subject` with session-sized spreads).
    """
    from neurocoach.eeg.simulate import EEGSimulatorParams, draw_subject

    if isinstance(params, EEGSimulatorParams):
        return draw_subject(rng, params, amplitude_sd=amplitude_sd,
                            latency_sd_s=latency_sd_s, mu_freq_sd_hz=0.3)
    _check_rng(rng)
    f = _lognormal(rng, amplitude_sd, 3)
    shift = float(rng.normal(0.0, latency_sd_s))
    return dataclasses.replace(
        params,
        aperiodic_rms_uv=params.aperiodic_rms_uv * f[0],
        errp_amplitudes_uv=tuple(a * f[1] for a in params.errp_amplitudes_uv),
        lateral_uv=params.lateral_uv * f[1],
        line_uv=params.line_uv * f[2],
        errp_latencies_s=tuple(max(0.1, t + shift) for t in params.errp_latencies_s),
    )


# ---------------------------------------------------------------------------------------
# topographies (weights per channel, dimensionless)
# ---------------------------------------------------------------------------------------


def _dist_cm(pos: np.ndarray, point: np.ndarray) -> np.ndarray:
    return 100.0 * np.linalg.norm(pos - point[None, :], axis=1)


def _topographies(params: Seed001Params) -> dict[str, np.ndarray]:
    pos = _positions_cached(tuple(params.channels), params.montage)
    ref = _make_montage(params.montage).get_positions()["ch_pos"]
    cz, oz, cpz = ref["Cz"], ref["Oz"], ref["CPz"]
    fp1, fp2 = ref["Fp1"], ref["Fp2"]
    # eyes sit below and in front of Fp1/Fp2
    eye_l = fp1 + np.array([0.0, 0.01, -0.03])
    eye_r = fp2 + np.array([0.0, 0.01, -0.03])
    lam = params.eog_length_cm
    heog = np.exp(-_dist_cm(pos, eye_l) / lam) - np.exp(-_dist_cm(pos, eye_r) / lam)
    heog /= np.abs(heog).max()
    veog = np.exp(-_dist_cm(pos, 0.5 * (eye_l + eye_r)) / lam)
    veog /= veog.max()
    x = pos[:, 0] / np.abs(pos[:, 0]).max()
    lateral = x * np.exp(-0.5 * (_dist_cm(pos, cpz) / 7.0) ** 2)
    lateral /= max(np.abs(lateral).max(), 1e-12)
    temporal_l = np.exp(-_dist_cm(pos, ref["T7"]) / 4.0)
    temporal_r = np.exp(-_dist_cm(pos, ref["T8"]) / 4.0)
    return {
        "errp": np.exp(-0.5 * (_dist_cm(pos, cz) / 6.0) ** 2),
        "vep": np.exp(-0.5 * (_dist_cm(pos, oz) / 5.0) ** 2),
        "alpha": np.maximum(np.exp(-_dist_cm(pos, oz) / 6.0), 0.2),
        "lateral": lateral,
        "heog": heog,
        "veog": veog,
        "muscle_l": temporal_l / temporal_l.max(),
        "muscle_r": temporal_r / temporal_r.max(),
    }


# ---------------------------------------------------------------------------------------
# generation
# ---------------------------------------------------------------------------------------


def _edge_pulse(t: np.ndarray, start: float, duration: float, edge: float = 0.03) -> np.ndarray:
    """Plateau of height 1 from ``start`` for ``duration`` with raised-cosine edges."""
    out = np.zeros_like(t)
    stop = start + duration
    up = (t >= start) & (t < start + edge)
    out[up] = 0.5 - 0.5 * np.cos(np.pi * (t[up] - start) / edge)
    out[(t >= start + edge) & (t < stop - edge)] = 1.0
    down = (t >= stop - edge) & (t < stop)
    out[down] = 0.5 + 0.5 * np.cos(np.pi * (t[down] - (stop - edge)) / edge)
    return out


def _add_local(x: np.ndarray, fs: float, onset_s: float, weights: np.ndarray,
               wave: np.ndarray) -> None:
    """Add ``weights[:, None] * wave`` to ``x`` starting at ``onset_s`` (clipped)."""
    i0 = int(round(onset_s * fs))
    j0, j1 = max(i0, 0), min(i0 + wave.size, x.shape[1])
    if j1 > j0:
        x[:, j0:j1] += weights[:, None] * wave[None, j0 - i0 : j1 - i0]


def _run_labels(rng: np.random.Generator, n: int) -> np.ndarray:
    reps = -(-n // len(SEED001_CLASSES))
    return rng.permutation(np.tile(np.arange(len(SEED001_CLASSES)), reps))[:n]


def _simulate_run(rng: np.random.Generator, params: Seed001Params, topo: dict,
                  gaze: np.ndarray, errors: np.ndarray, line_amp: np.ndarray,
                  line_phase: float) -> tuple[np.ndarray, dict]:
    """One run. ``gaze`` (n_movements,): where the robot went, in baskets from the
    centre (the eyes follow it); ``errors``: the error the observer judges, in baskets
    from the chosen one (the ErrP and its lateral component follow it). In the
    calibration experiment the centre is the chosen basket and the two are equal."""
    fs = params.sfreq_hz
    n_ch = len(params.channels)
    T = int(round(params.run_s * fs))
    n_fft = scipy.fft.next_fast_len(T + int(fs), real=True)
    n_fft += n_fft % 2
    freqs = np.fft.rfftfreq(n_fft, d=1.0 / fs)
    chol = _mixing_cached(tuple(params.channels), params.montage, params.spatial_length_cm)

    def mixed(psd: np.ndarray) -> np.ndarray:
        return chol @ _coloured_noise(rng, (n_ch,), T, psd, n_fft)

    psd_ap = (freqs**2 + params.aperiodic_knee_hz**2) ** (-params.aperiodic_exponent / 2)
    x = mixed(psd_ap) * (params.aperiodic_rms_uv * _UV)
    psd_a = np.exp(-0.5 * ((freqs - params.alpha_freq_hz) / params.alpha_bandwidth_hz) ** 2)
    x += mixed(psd_a) * (params.alpha_rms_uv * _UV) * topo["alpha"][:, None]

    t_run = np.arange(T) / fs
    x += (line_amp[:, None] * _UV) * (
        np.sin(2 * np.pi * params.line_freq_hz * t_run + line_phase)[None, :]
        + (1 / 3) * np.sin(2 * np.pi * 2 * params.line_freq_hz * t_run + 2 * line_phase)[None]
        * (2 * params.line_freq_hz < fs / 2))

    # stimulus times
    seq_s = params.countdown_s + params.movements_per_sequence * params.movement_s
    stim = np.array([s * seq_s + params.countdown_s + m * params.movement_s + params.initial_s
                     for s in range(params.sequences_per_run)
                     for m in range(params.movements_per_sequence)])
    n_mov = stim.size

    # evoked responses, ErrP and lateral component: one window per movement
    win = np.arange(int(round(params.final_s * fs))) / fs
    vep = sum(a * np.exp(-0.5 * ((win - lat) / w) ** 2) for lat, a, w in zip(
        params.vep_latencies_s, params.vep_amplitudes_uv, params.vep_widths_s, strict=True))
    sig = np.sqrt(np.log1p(params.errp_amplitude_cv**2))
    for k in range(n_mov):
        _add_local(x, fs, stim[k], topo["vep"] * _UV, vep)
        size = abs(int(errors[k]))
        if size == 0:
            continue
        jit = params.errp_jitter_s * rng.standard_normal()
        gain = np.exp(sig * rng.standard_normal() - 0.5 * sig**2)
        gain *= (params.errp_small_gain if size == 1 else 1.0) * params.snr
        tt = win - jit
        errp = sum(a * np.exp(-0.5 * ((tt - lat) / w) ** 2) for lat, a, w in zip(
            params.errp_latencies_s, params.errp_amplitudes_uv, params.errp_widths_s,
            strict=True))
        _add_local(x, fs, stim[k], topo["errp"] * (gain * _UV), errp)
        lat_wave = np.exp(-0.5 * ((tt - params.lateral_latency_s) / params.lateral_width_s) ** 2)
        side = -np.sign(errors[k])  # positive over the hemisphere opposite the error
        _add_local(x, fs, stim[k], topo["lateral"] * (side * size * params.lateral_uv
                                                     * params.snr * _UV), lat_wave)

    # eye movements: to the basket after the stimulus, back when the robot returns
    onset = np.clip(params.eog_latency_s + params.eog_latency_sd_s * rng.standard_normal(n_mov),
                    0.2, 0.3)
    dur = rng.uniform(params.eog_min_duration_s, params.eog_max_duration_s, n_mov)
    n_win = int(round(0.45 * fs))
    tw = np.arange(n_win) / fs
    for k in range(n_mov):
        pulse = _edge_pulse(tw, 0.0, dur[k])
        # leftward look (negative offset) makes the left-eye side positive
        amp = -gaze[k] * params.eog_uv_per_basket * _UV
        if amp:
            _add_local(x, fs, stim[k] + onset[k], topo["heog"] * amp, pulse)
            back = onset[k] + params.eog_latency_sd_s * rng.standard_normal()
            _add_local(x, fs, stim[k] + params.final_s + back, -topo["heog"] * amp,
                       _edge_pulse(tw, 0.0, rng.uniform(params.eog_min_duration_s,
                                                        params.eog_max_duration_s)))

    # blinks: Poisson, rare inside sequences, frequent in countdowns
    in_seq = np.zeros(T, bool)
    for s in range(params.sequences_per_run):
        a = int(round((s * seq_s + params.countdown_s) * fs))
        in_seq[a : int(round((s + 1) * seq_s * fs))] = True
    rate = np.where(in_seq, params.blink_rate_sequence_hz, params.blink_rate_countdown_hz) / fs
    blinks = np.flatnonzero(rng.random(T) < rate) / fs
    tb = np.arange(int(round(0.4 * fs))) / fs
    blink_wave = np.exp(-0.5 * ((tb - 0.12) / 0.045) ** 2)
    for b in blinks:
        _add_local(x, fs, b, topo["veog"] * (params.blink_uv * _UV), blink_wave)

    # muscle bursts: 20-100 Hz noise on one temporal side
    bursts = np.flatnonzero(rng.random(T) < params.muscle_rate_hz / fs) / fs
    hi = min(100.0, 0.45 * fs)
    sos = scipy.signal.butter(4, [20.0, hi], btype="bandpass", fs=fs, output="sos")
    for b in bursts:
        n_b = int(round(rng.uniform(0.2, 0.6) * fs))
        noise = scipy.signal.sosfilt(sos, rng.standard_normal(n_b + 64))[64:]
        noise *= params.muscle_rms_uv * _UV / max(noise.std(), 1e-30)
        noise *= np.hanning(n_b)
        side = topo["muscle_l"] if rng.random() < 0.5 else topo["muscle_r"]
        _add_local(x, fs, b, side, noise)

    truth = {"stimulus_s": stim, "saccade_onset_s": onset, "saccade_duration_s": dur,
             "blink_s": blinks, "muscle_s": bursts}
    return x, truth


def simulate_seed001(
    rng: np.random.Generator,
    params: Seed001Params = SEED001_DEFAULT,
    n_runs: int = 12,
    *,
    return_truth: bool = False,
) -> mne.io.RawArray | tuple[mne.io.RawArray, Seed001Truth]:
    """Simulate one session of seed 001's protocol as one continuous recording.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness.
    params : Seed001Params
        One participant in one session (:func:`draw_subject_seed001`,
        :func:`draw_session`).
    n_runs : int
        Runs of five sequences of ten movements (12 in the paper, about 120 movements
        per basket). Baskets are balanced within each run, in random order.
    return_truth : bool
        Also return the :class:`Seed001Truth` (artifact times).

    Returns
    -------
    raw : mne.io.RawArray
        ``(32 channels, n_times)`` in volts, montage set, ``info['line_freq']`` set.
        Annotations: one per movement at the stimulus, duration ``final_s``,
        description from :data:`SEED001_EVENT_LABELS`; one ``'countdown'`` per
        sequence. Runs are joined end to end (the paper's 2-minute breaks are not
        simulated).
    truth : Seed001Truth
        Only with ``return_truth``.
    """
    _check_rng(rng)
    if not isinstance(params, Seed001Params):
        raise InputError(f"params must be a Seed001Params; got {type(params).__name__}.")
    n_runs = check_int("n_runs", n_runs, min_value=1, max_value=1000)
    topo = _topographies(params)
    n_ch = len(params.channels)
    line_amp = params.line_uv * np.exp(rng.normal(0.0, 0.5, n_ch))
    line_phase = float(rng.uniform(0, 2 * np.pi))
    chunks, stim, labels, onset, dur, blinks, muscles = [], [], [], [], [], [], []
    for r in range(n_runs):
        lab = _run_labels(rng, params.movements_per_run)
        offsets = np.array([_OFFSET[SEED001_CLASSES[k]] for k in lab])
        x, tr = _simulate_run(rng, params, topo, offsets, offsets, line_amp, line_phase)
        t0 = r * params.run_s
        chunks.append(x)
        stim.append(tr["stimulus_s"] + t0)
        labels.append(lab)
        onset.append(tr["saccade_onset_s"])
        dur.append(tr["saccade_duration_s"])
        blinks.append(tr["blink_s"] + t0)
        muscles.append(tr["muscle_s"] + t0)
    info = mne.create_info(list(params.channels), params.sfreq_hz, ch_types="eeg")
    raw = mne.io.RawArray(np.concatenate(chunks, axis=1), info, verbose="error")
    raw.set_montage(_make_montage(params.montage), verbose="error")
    raw.info["line_freq"] = params.line_freq_hz
    stim_s, labels_a = np.concatenate(stim), np.concatenate(labels)
    seq_s = params.countdown_s + params.movements_per_sequence * params.movement_s
    n_seq = n_runs * params.sequences_per_run
    countdowns = np.arange(n_seq) * seq_s
    onsets = np.r_[countdowns, stim_s]
    durations = np.r_[np.full(n_seq, params.countdown_s), np.full(stim_s.size, params.final_s)]
    desc = ["countdown"] * n_seq + [SEED001_EVENT_LABELS[SEED001_CLASSES[k]] for k in labels_a]
    order = np.argsort(onsets, kind="stable")
    raw.set_annotations(mne.Annotations(onsets[order], durations[order],
                                        np.asarray(desc)[order]))
    logger.debug("simulated seed-001 session: %d runs, %d movements", n_runs, stim_s.size)
    if not return_truth:
        return raw
    truth = Seed001Truth(stim_s, labels_a, np.concatenate(onset), np.concatenate(dur),
                         np.concatenate(blinks), np.concatenate(muscles))
    return raw, truth


class Seed001Observer:
    """One simulated observer watching the robot live: the EEG of one movement at a time.

    The live lab cannot simulate a whole run ahead: the robot's next basket depends on
    what the learner just decoded. Each :meth:`movement` is a short recording of its
    own (``lead_s`` of background, the stimulus, ``final_s`` after it) with the same
    brain as :func:`simulate_seed001`: the visual response, the ErrP and its lateral
    component following the error relative to the basket the observer judges against,
    the eyes following the robot, blinks, muscle and mains.

    Parameters
    ----------
    rng : numpy.random.Generator
        Draws the session's mains amplitude and phase.
    params : Seed001Params
        The participant in this session.
    lead_s : float
        Background before each stimulus, s.
    """

    def __init__(self, rng: np.random.Generator, params: Seed001Params = SEED001_DEFAULT,
                 lead_s: float = 1.5) -> None:
        _check_rng(rng)
        if not isinstance(params, Seed001Params):
            raise InputError(f"params must be a Seed001Params; got {type(params).__name__}.")
        lead_s = check_float("lead_s", lead_s, min_value=0.5, max_value=10.0)
        self.params = dataclasses.replace(params, countdown_s=1e-3, initial_s=lead_s - 1e-3,
                                          movements_per_sequence=1, sequences_per_run=1)
        self.topo = _topographies(params)
        self.line_amp = params.line_uv * np.exp(rng.normal(0.0, 0.5, len(params.channels)))
        self.line_phase = float(rng.uniform(0, 2 * np.pi))

    @property
    def stimulus_s(self) -> float:
        """Time of the stimulus within each :meth:`movement`'s recording, s."""
        return self.params.countdown_s + self.params.initial_s

    @property
    def duration_s(self) -> float:
        """Length of each :meth:`movement`'s recording, s."""
        return self.params.run_s

    def movement(self, rng: np.random.Generator, basket: int | None, judged: int) -> np.ndarray:
        """The EEG of one movement, ``(n_channels, n_times)`` volts.

        Parameters
        ----------
        rng : numpy.random.Generator
        basket : int or None
            The basket the robot reaches (0-4 from the left); None: no movement (the
            robot rests; the recording still holds a visual response to the screen).
        judged : int
            The basket the observer judges against (0-4): the centre in calibration,
            the chosen one in the transfer.
        """
        gaze = np.array([0 if basket is None else int(basket) - 2])
        error = np.array([0 if basket is None else int(basket) - int(judged)])
        x, _ = _simulate_run(rng, self.params, self.topo, gaze, error, self.line_amp,
                             self.line_phase)
        return x


def _transfer_label(basket0: int, error: int) -> str:
    return f"basket{basket0 + 1}/error{error:+d}"


def simulate_seed001_transfer(rng: np.random.Generator, params: Seed001Params,
                              chosen_basket: int, n_trials: int = 12) -> mne.io.RawArray:
    """Simulate the transfer experiment: the observer judges against a chosen basket.

    Parameters
    ----------
    rng : numpy.random.Generator
    params : Seed001Params
        The participant in this session.
    chosen_basket : int
        The basket the observer chose, 1-5 from the left.
    n_trials : int
        Trials of 5 sequences x 10 movements; baskets balanced within each trial.

    Returns
    -------
    mne.io.RawArray
        ``(32 channels, n_times)`` volts; one annotation per movement at the stimulus,
        ``'basket<b>/error<e>'`` (``b`` 1-5 reached, ``e`` the signed error in baskets
        relative to the chosen one, negative to the left); ``'countdown'`` per sequence.
    """
    _check_rng(rng)
    if not isinstance(params, Seed001Params):
        raise InputError(f"params must be a Seed001Params; got {type(params).__name__}.")
    chosen0 = check_int("chosen_basket", chosen_basket, min_value=1,
                        max_value=len(SEED001_CLASSES)) - 1
    n_trials = check_int("n_trials", n_trials, min_value=1, max_value=1000)
    topo = _topographies(params)
    n_ch = len(params.channels)
    line_amp = params.line_uv * np.exp(rng.normal(0.0, 0.5, n_ch))
    line_phase = float(rng.uniform(0, 2 * np.pi))
    chunks, onsets, desc = [], [], []
    seq_s = params.countdown_s + params.movements_per_sequence * params.movement_s
    for r in range(n_trials):
        baskets = _run_labels(rng, params.movements_per_run)
        x, truth = _simulate_run(rng, params, topo, baskets - 2, baskets - chosen0,
                                 line_amp, line_phase)
        stim = truth["stimulus_s"]
        t0 = r * params.run_s
        chunks.append(x)
        for s in range(params.sequences_per_run):
            onsets.append(t0 + s * seq_s)
            desc.append("countdown")
        onsets.extend((stim + t0).tolist())
        desc.extend(_transfer_label(int(b), int(b) - chosen0) for b in baskets)
    info = mne.create_info(list(params.channels), params.sfreq_hz, ch_types="eeg")
    raw = mne.io.RawArray(np.concatenate(chunks, axis=1), info, verbose="error")
    raw.set_montage(_make_montage(params.montage), verbose="error")
    raw.info["line_freq"] = params.line_freq_hz
    order = np.argsort(onsets, kind="stable")
    durations = np.where(np.asarray(desc) == "countdown", params.countdown_s, params.final_s)
    raw.set_annotations(mne.Annotations(np.asarray(onsets)[order], durations[order],
                                        np.asarray(desc)[order]))
    return raw



def seed001_epochs(raw: mne.io.BaseRaw, tmin_s: float = -0.2, tmax_s: float | None = None,
                   picks: list[str] | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Cut a seed-001 recording into stimulus-locked epochs with class labels.

    Parameters
    ----------
    raw : mne.io.BaseRaw
        A recording whose annotations use :data:`SEED001_EVENT_LABELS`.
    tmin_s, tmax_s : float
        Epoch limits around each stimulus, seconds; ``tmax_s`` defaults to one sample
        short of 1 s (the robot returns 1 s after the stimulus).
    picks : list of str, optional
        Channels (default: all EEG channels, in the recording's order).

    Returns
    -------
    X : ndarray, shape (n_epochs, n_channels, n_times)
        Volts; no baseline correction.
    y : ndarray of int, shape (n_epochs,)
        Index into :data:`SEED001_CLASSES`.
    tmin_s : float
        Time of the first sample relative to the stimulus, s.
    """
    if tmax_s is None:
        tmax_s = 1.0 - 1.0 / raw.info["sfreq"]
    code = {SEED001_EVENT_LABELS[c]: i + 1 for i, c in enumerate(SEED001_CLASSES)}
    present = set(raw.annotations.description)
    event_id = {k: v for k, v in code.items() if k in present}
    if not event_id:
        raise InputError(
            "the recording has none of the seed-001 event labels "
            f"{sorted(code)}; annotate the stimuli with them.")
    events, _ = mne.events_from_annotations(raw, event_id=event_id, verbose="error")
    epochs = mne.Epochs(raw, events, event_id, tmin=tmin_s, tmax=tmax_s, baseline=None,
                        picks=picks if picks is not None else "eeg", preload=True,
                        reject_by_annotation=False, verbose="error")
    if len(epochs) < len(events):
        raise InputError(
            f"{len(events) - len(epochs)} stimuli lie too close to the recording's edges "
            f"for epochs of {tmin_s}..{tmax_s} s; shorten the epoch.")
    return epochs.get_data(copy=False), epochs.events[:, 2] - 1, float(epochs.tmin)
