"""Tests of the seed-000 EEG simulator (neurocoach.eeg.simulate)."""

from __future__ import annotations

import dataclasses
import inspect
import time

import mne
import numpy as np
import pytest
import scipy.signal

import neurocoach.eeg.simulate as simulate_module
from neurocoach._validate import InputError
from neurocoach.eeg.simulate import (
    SEED000_CHANNELS,
    SEED000_SFREQ_HZ,
    TYPICAL_BLINK_UV,
    EEGSimulatorParams,
    blink_field,
    blink_waveform,
    draw_subject,
    n_times,
    phase_slices,
    raw_to_trials,
    simulate_trials,
    spatial_correlation,
    trials_to_raw,
)

P = EEGSimulatorParams()
CH = {name: i for i, name in enumerate(SEED000_CHANNELS)}
FS = SEED000_SFREQ_HZ


def _rest(n: int, seed: int, params: EEGSimulatorParams = P) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return simulate_trials(np.zeros(n, bool), np.zeros(n, bool), rng, params)


def test_layout_and_phases():
    assert SEED000_CHANNELS == ("C3", "C4", "P3", "P4", "Fz", "Cz", "Pz")
    assert FS == 200.0
    assert n_times(P) == P.n_times == 690
    sl = phase_slices(P)
    assert list(sl) == ["fixation", "mpe", "flight", "decide"]
    assert (sl["fixation"], sl["mpe"], sl["flight"], sl["decide"]) == (
        slice(0, 200), slice(200, 400), slice(400, 560), slice(560, 690)
    )
    x = simulate_trials(np.ones(3, bool), np.array([True, False, True]),
                        np.random.default_rng(0))
    assert x.shape == (3, 7, 690)
    assert x.dtype == np.float64


def test_amplitudes_are_physiological_in_volts():
    x = _rest(100, 1)
    rms_uv = np.sqrt((x**2).mean(axis=(0, 2))) * 1e6
    # "tens of microvolts": every channel between 10 and 40 uV RMS
    assert np.all(rms_uv > 10) and np.all(rms_uv < 40), rms_uv


def test_background_spectrum_has_power_law_slope_and_alpha_peak():
    x = _rest(200, 2)
    f, pxx = scipy.signal.welch(x, fs=FS, nperseg=200, axis=-1)
    psd = pxx.mean(axis=0)  # (n_channels, n_freqs), V^2/Hz
    # outside the mu (10 Hz) and beta (20 Hz) lines and above the 1 Hz knee
    fit = ((f >= 3) & (f <= 6)) | ((f >= 34) & (f <= 70))
    for ch in ("C3", "Fz", "Pz"):
        slope, intercept = np.polyfit(np.log10(f[fit]), np.log10(psd[CH[ch], fit]), 1)
        assert slope == pytest.approx(-P.aperiodic_exponent, abs=0.2), (ch, slope)
        # alpha peak: PSD at 10 Hz stands above the fitted aperiodic line
        line_10 = 10 ** (intercept + slope * np.log10(10.0))
        ratio = psd[CH[ch], f == 10.0][0] / line_10
        assert ratio > (3.0 if ch != "Fz" else 1.3), (ch, ratio)


def test_erd_lowers_8_30_hz_power_over_motor_cortex_during_mpe():
    n = 200
    rng = np.random.default_rng(3)
    x_move = simulate_trials(np.ones(n, bool), np.zeros(n, bool), rng)
    x_rest = simulate_trials(np.zeros(n, bool), np.zeros(n, bool), rng)
    mpe = phase_slices(P)["mpe"]
    psd_move = mne.time_frequency.psd_array_welch(
        x_move[:, :, mpe], FS, fmin=8, fmax=30, n_fft=200, verbose="error"
    )[0]
    psd_rest = mne.time_frequency.psd_array_welch(
        x_rest[:, :, mpe], FS, fmin=8, fmax=30, n_fft=200, verbose="error"
    )[0]
    ratio = psd_move.sum(-1).mean(0) / psd_rest.sum(-1).mean(0)  # per channel
    assert ratio[CH["C3"]] < 0.8 and ratio[CH["C4"]] < 0.85, ratio
    # weaker over parietal electrodes, absent at Fz
    assert ratio[CH["C3"]] < ratio[CH["P3"]] < 1.0
    assert ratio[CH["C4"]] < ratio[CH["P4"]]
    assert ratio[CH["Fz"]] > 0.9
    # no ERD in the fixation window
    fix = phase_slices(P)["fixation"]
    pf = [scipy.signal.welch(x[:, CH["C3"], fix], fs=FS, nperseg=200)[1][:, 8:31].sum()
          for x in (x_move, x_rest)]
    assert pf[0] / pf[1] == pytest.approx(1.0, abs=0.15)


def test_post_movement_beta_rebound():
    n = 200
    rng = np.random.default_rng(4)
    x_move = simulate_trials(np.ones(n, bool), np.zeros(n, bool), rng)
    x_rest = simulate_trials(np.zeros(n, bool), np.zeros(n, bool), rng)
    flight = phase_slices(P)["flight"]
    f, p_move = scipy.signal.welch(x_move[:, CH["C3"], flight], fs=FS, nperseg=160)
    _, p_rest = scipy.signal.welch(x_rest[:, CH["C3"], flight], fs=FS, nperseg=160)
    beta = (f >= 16) & (f <= 26)
    assert p_move[:, beta].sum() / p_rest[:, beta].sum() > 1.15


def test_errp_difference_at_cz_is_positive_negative_positive():
    # quiet background so that 200 trials per class resolve the waveform, and no
    # latency jitter so that the average is the single-trial template (the
    # components overlap: jitter smears the small early positivity most)
    quiet = dataclasses.replace(P, aperiodic_rms_uv=2.0, mu_rms_uv=1.0, beta_rms_uv=0.5,
                                errp_jitter_s=0.0)
    n = 200
    rng = np.random.default_rng(5)
    errp = np.r_[np.ones(n, bool), np.zeros(n, bool)]
    x = simulate_trials(np.ones(2 * n, bool), errp, rng, quiet)
    diff_uv = (x[errp].mean(0) - x[~errp].mean(0))[CH["Cz"]] * 1e6
    t0 = phase_slices(quiet)["flight"].start / FS
    lat = quiet.errp_latencies_s

    def at(t):
        return diff_uv[int(round((t0 + t) * FS))]

    assert at(lat[0]) > 0.5
    assert at(lat[1]) < -1.5
    assert at(lat[2]) > 1.5
    # the negative peak lies near its documented latency
    win = slice(int((t0 + 0.28) * FS), int((t0 + 0.42) * FS))
    t_min = (win.start + np.argmin(diff_uv[win])) / FS - t0
    assert t_min == pytest.approx(lat[1], abs=0.03)
    # nothing before flight onset; strongest at Cz among the midline electrodes
    assert np.abs(diff_uv[: int(t0 * FS)]).max() < 1.0
    peak = {ch: np.abs((x[errp].mean(0) - x[~errp].mean(0))[CH[ch]]).max()
            for ch in ("Fz", "Cz", "Pz")}
    assert peak["Cz"] > peak["Fz"] and peak["Cz"] > peak["Pz"]
    # with the default jitter the average keeps its signs but loses amplitude
    jit = dataclasses.replace(quiet, errp_jitter_s=P.errp_jitter_s)
    xj = simulate_trials(np.ones(2 * n, bool), errp, np.random.default_rng(5), jit)
    dj = (xj[errp].mean(0) - xj[~errp].mean(0))[CH["Cz"]] * 1e6
    assert dj[int(round((t0 + lat[1]) * FS))] < -1.0
    assert dj[int(round((t0 + lat[2]) * FS))] > 1.0
    assert np.ptp(dj) < np.ptp(diff_uv)


def test_near_channels_correlate_more_than_far_channels():
    x = _rest(100, 6)
    flat = np.transpose(x, (1, 0, 2)).reshape(7, -1)
    corr = np.corrcoef(flat)
    assert corr[CH["C3"], CH["P3"]] > corr[CH["C3"], CH["C4"]] + 0.1
    assert corr[CH["C4"], CH["P4"]] > corr[CH["C4"], CH["C3"]] + 0.1
    model = spatial_correlation(P)
    assert np.allclose(np.diag(model), 1.0)
    assert model[CH["C3"], CH["P3"]] > model[CH["C3"], CH["C4"]]


def test_same_seed_same_array_and_rng_only_source():
    erd = np.array([True, False, True, True])
    errp = np.array([False, False, True, True])
    a = simulate_trials(erd, errp, np.random.default_rng(42))
    b = simulate_trials(erd, errp, np.random.default_rng(42))
    c = simulate_trials(erd, errp, np.random.default_rng(43))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_trials_to_raw_round_trips_annotations_and_data():
    rng = np.random.default_rng(7)
    erd = np.array([True, True, False, True])
    errp = np.array([True, False, False, True])
    x = simulate_trials(erd, errp, rng)
    raw = trials_to_raw(x, errp, erd, P)
    assert isinstance(raw, mne.io.RawArray)
    assert raw.ch_names == list(SEED000_CHANNELS)
    assert raw.info["sfreq"] == FS
    assert raw.get_montage() is not None
    ann = raw.annotations
    assert len(ann) == 4 * 4
    expected = []
    for k in range(4):
        expected += ["fixation", "mpe/move" if erd[k] else "mpe/rest",
                     "flight/error" if errp[k] else "flight/correct", "decide"]
    assert list(ann.description) == expected
    onsets = np.asarray(ann.onset)
    np.testing.assert_allclose(onsets[::4], np.arange(4) * 690 / FS)
    np.testing.assert_allclose(onsets[2::4], np.arange(4) * 690 / FS + 2.0)
    np.testing.assert_allclose(ann.duration[:4], [1.0, 1.0, 0.8, 0.65])
    back, erd_back, errp_back = raw_to_trials(raw, P)
    np.testing.assert_allclose(back, x)
    np.testing.assert_array_equal(erd_back, erd)
    np.testing.assert_array_equal(errp_back, errp)
    # MNE's tag matching: 'flight' selects both outcomes
    events, event_id = mne.events_from_annotations(raw, verbose="error")
    assert {"flight/error", "flight/correct"} <= set(event_id)
    epochs = mne.Epochs(raw, events, event_id, tmin=0, tmax=0.795, baseline=None,
                        preload=True, verbose="error")
    assert len(epochs["flight"]) == 4 and len(epochs["flight/error"]) == 2


def test_draw_subject_perturbs_and_is_reproducible():
    a = draw_subject(np.random.default_rng(8))
    b = draw_subject(np.random.default_rng(8))
    c = draw_subject(np.random.default_rng(9))
    assert a == b and a != c and a != P
    assert isinstance(a, EEGSimulatorParams)
    for s in (a, c):
        assert 8.0 <= s.mu_freq_hz <= 13.0
        assert 0.0 <= s.erd_mu_depth <= 0.95
        assert np.sign(s.errp_amplitudes_uv).tolist() == [1, -1, 1]
        assert isinstance(s.aperiodic_rms_uv, float)
    x = simulate_trials(np.ones(2, bool), np.ones(2, bool), np.random.default_rng(0), a)
    assert x.shape == (2, 7, 690)
    same = draw_subject(np.random.default_rng(1), amplitude_sd=0.0, latency_sd_s=0.0,
                        mu_freq_sd_hz=0.0)
    assert same == P


def test_snr_scales_task_signals_only():
    loud = dataclasses.replace(P, snr=2.0)
    erd = np.zeros(5, bool)
    errp = np.zeros(5, bool)
    # no task signal: identical background whatever the snr
    a = simulate_trials(erd, errp, np.random.default_rng(0), P)
    b = simulate_trials(erd, errp, np.random.default_rng(0), loud)
    np.testing.assert_allclose(a, b)
    errp[:] = True
    a = simulate_trials(erd, errp, np.random.default_rng(0), P)
    b = simulate_trials(erd, errp, np.random.default_rng(0), loud)
    c = simulate_trials(erd, ~errp, np.random.default_rng(0), P)
    np.testing.assert_allclose(b - c, 2.0 * (a - c), atol=1e-15)


def test_blinks_are_added_on_top_of_the_same_brain_signals():
    """Issue 24 item 2: blinks (off by default) leave a trial's brain signals as they were."""
    blinking = dataclasses.replace(P, blink_uv=TYPICAL_BLINK_UV)
    n = 200
    erd, errp = np.ones(n, bool), np.arange(n) % 2 == 0
    brain = simulate_trials(erd, errp, np.random.default_rng(4), P)
    both = simulate_trials(erd, errp, np.random.default_rng(4), blinking)
    assert P.blink_uv == 0.0
    blinks = both - brain
    field = blink_field(blinking)
    # one time course per trial, spread over the channels by the field
    course = blinks[:, CH["Fz"]] / field[CH["Fz"]]
    np.testing.assert_allclose(blinks, field[None, :, None] * course[:, None, :], atol=1e-18)
    assert field[CH["Fz"]] > field[CH["Cz"]] > field[CH["Pz"]]
    assert field[CH["Fz"]] == pytest.approx(0.38, abs=0.01)
    # onsets: a Poisson process of blink_rate_hz over the trials' time; a lone blink
    # peaks at blink_uv times the field (overlapping ones add up)
    found = [scipy.signal.find_peaks(c, height=0.5 * TYPICAL_BLINK_UV * 1e-6)[1]
             for c in course]
    heights = np.concatenate([f["peak_heights"] for f in found])
    expected = blinking.blink_rate_hz * n * n_times(P) / FS
    assert abs(heights.size - expected) < 4 * np.sqrt(expected)
    assert np.median(heights) == pytest.approx(TYPICAL_BLINK_UV * 1e-6, rel=0.05)
    assert blink_waveform(FS).argmax() / FS == pytest.approx(0.12, abs=0.005)


def test_bad_input_raises_input_error():
    ok = np.ones(3, bool)
    with pytest.raises(InputError, match="rng"):
        simulate_trials(ok, ok, 0)
    with pytest.raises(InputError, match="errp"):
        simulate_trials(ok, np.ones(4, bool), np.random.default_rng(0))
    with pytest.raises(InputError, match="erd"):
        simulate_trials(np.ones((3, 2), bool), ok, np.random.default_rng(0))
    with pytest.raises(InputError, match="snr"):
        EEGSimulatorParams(snr=0.0)
    with pytest.raises(InputError, match="mu_weights"):
        EEGSimulatorParams(mu_weights=(1.0, 1.0))
    with pytest.raises(InputError, match="erd_mu_depth"):
        EEGSimulatorParams(erd_mu_depth=1.5)
    with pytest.raises(InputError, match="not on montage"):
        simulate_trials(np.ones(1, bool), np.ones(1, bool), np.random.default_rng(0),
                        EEGSimulatorParams(channels=("C3", "C4", "P3", "P4", "Fz", "Cz",
                                                     "XX")))
    with pytest.raises(InputError, match="blink_uv"):
        EEGSimulatorParams(blink_uv=-1.0)
    with pytest.raises(InputError, match="blink_rate_hz"):
        EEGSimulatorParams(blink_rate_hz=50.0)
    with pytest.raises(InputError, match="trials must have shape"):
        trials_to_raw(np.zeros((2, 7, 10)), np.zeros(2, bool))


def test_params_are_frozen_and_documented():
    with pytest.raises(dataclasses.FrozenInstanceError):
        P.snr = 2.0  # type: ignore[misc]
    fields = [f.name for f in dataclasses.fields(EEGSimulatorParams)]
    unitless = {"channels", "montage", "snr", "mu_weights", "beta_weights",
                "erd_weights", "errp_weights", "erd_mu_depth", "erd_beta_depth",
                "erd_depth_sd", "ers_power_gain", "aperiodic_exponent",
                "errp_amplitude_cv"}
    units = ("_s", "_hz", "_uv", "_cm")
    for name in fields:
        assert name in unitless or name.endswith(units), name
    src = inspect.getsource(simulate_module)
    for name in fields:  # a docstring line follows every field
        i = src.index(f"    {name}: ")
        assert '"""' in src[i: src.index("\n", src.index("\n", i) + 1) + 1], name


def test_simulation_is_fast():
    erd = np.ones(500, bool)
    errp = np.random.default_rng(0).random(500) < 0.5
    simulate_trials(erd[:2], errp[:2], np.random.default_rng(0))  # warm caches
    t = time.perf_counter()
    simulate_trials(erd, errp, np.random.default_rng(1))
    assert time.perf_counter() - t < 2.0
