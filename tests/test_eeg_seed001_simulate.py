"""Tests of the seed-001 simulator (neurocoach.eeg.simulate_seed001)."""

from __future__ import annotations

import dataclasses
import time

import mne
import numpy as np
import pytest
import scipy.signal

from neurocoach._validate import InputError
from neurocoach.eeg.montages import SEED001_BIPOLAR_PAIRS, SEED001_CHANNELS, BipolarMontage
from neurocoach.eeg.simulate_seed001 import (
    SEED001_DEFAULT,
    SEED001_EVENT_LABELS,
    Seed001Params,
    draw_session,
    draw_subject_seed001,
    seed001_epochs,
    simulate_seed001,
)

CH = {c: i for i, c in enumerate(SEED001_CHANNELS)}
QUIET = dataclasses.replace(SEED001_DEFAULT, aperiodic_rms_uv=2.0, alpha_rms_uv=1.0,
                            blink_uv=0.0, muscle_rms_uv=0.0, line_uv=0.0, errp_jitter_s=0.0,
                            errp_amplitude_cv=0.0)


@pytest.fixture(scope="module")
def quiet():
    raw, truth = simulate_seed001(np.random.default_rng(0), QUIET, n_runs=2, return_truth=True)
    X, y, t0 = seed001_epochs(raw)
    return raw, truth, X, y, t0


def test_layout_annotations_and_balance(quiet):
    raw, truth, X, y, t0 = quiet
    assert raw.ch_names == list(SEED001_CHANNELS) and len(raw.ch_names) == 32
    assert raw.info["sfreq"] == 256.0 and raw.info["line_freq"] == 50.0
    assert raw.get_montage() is not None
    assert raw.times[-1] == pytest.approx(2 * SEED001_DEFAULT.run_s - 1 / 256)
    desc = list(raw.annotations.description)
    assert desc.count("countdown") == 10
    assert X.shape == (100, 32, 307) and np.bincount(y).tolist() == [20] * 5
    np.testing.assert_array_equal(y, truth.labels)
    # MNE's tags select across classes
    events, event_id = mne.events_from_annotations(raw, verbose="error")
    epochs = mne.Epochs(raw, events, event_id, tmin=0, tmax=0.5, baseline=None,
                        verbose="error", preload=True)
    assert len(epochs["error"]) == 80 and len(epochs["left"]) == 40
    assert len(epochs["error/large"]) == 40 and len(epochs["correct"]) == 20
    assert set(SEED001_EVENT_LABELS.values()) <= set(desc)


def test_errp_grows_with_error_size_at_cz(quiet):
    _, _, X, y, t0 = quiet
    t = t0 + np.arange(X.shape[2]) / 256
    cz = X[:, CH["Cz"]] * 1e6
    k = int(np.argmin(np.abs(t - QUIET.errp_latencies_s[1])))  # the N3 negativity
    large, small, correct = cz[(y == 0) | (y == 4), k], cz[(y == 1) | (y == 3), k], cz[y == 2, k]
    assert large.mean() < small.mean() - 1.0 < correct.mean() - 2.0
    # shape at Cz: positive ~0.3 s, negative ~0.4 s, positive ~0.6 s (error - correct)
    d = cz[(y == 0) | (y == 4)].mean(0) - cz[y == 2].mean(0)
    at = {lat: d[int(np.argmin(np.abs(t - lat)))] for lat in QUIET.errp_latencies_s}
    assert at[0.30] > 1.0 and at[0.40] < -3.0 and at[0.60] > 2.0
    assert np.abs(d[t < 0]).max() < 2.0  # background only (about 0.6 uV standard error)


def test_lateral_component_and_eye_movement_follow_the_side(quiet):
    _, truth, X, y, t0 = quiet
    t = t0 + np.arange(X.shape[2]) / 256
    left, right = X[y < 2].mean(0), X[y > 2].mean(0)
    k_eye = int(np.argmin(np.abs(t - 0.32)))
    # left look: left-eye electrodes positive, right-eye ones negative (seed Fig. 2b)
    assert (left - right)[CH["Fp1"], k_eye] > 20e-6
    assert (left - right)[CH["Fp2"], k_eye] < -20e-6
    assert (left - right)[CH["F7"], k_eye] > 10e-6
    # posterior sites barely see it
    assert abs((left - right)[CH["Pz"], k_eye]) < 2e-6
    # no eye movement for the central basket
    assert np.abs(X[y == 2][:, CH["F7"]].mean(0)).max() < 4e-6
    # saccade timing: 0.2-0.3 s after the stimulus, at most 0.4 s long
    assert truth.saccade_onset_s.min() >= 0.2 and truth.saccade_onset_s.max() <= 0.3
    assert truth.saccade_duration_s.max() <= 0.4
    # lateralised brain component (seen without the eye artifact, which reaches the
    # centro-parietal sites weakly): sign flips across hemispheres
    no_eog = dataclasses.replace(QUIET, eog_uv_per_basket=0.0)
    Xn, yn, _ = seed001_epochs(simulate_seed001(np.random.default_rng(9), no_eog, 2))
    lat = Xn[yn < 2].mean(0) - Xn[yn > 2].mean(0)
    k_lat = int(np.argmin(np.abs(t - QUIET.lateral_latency_s)))
    assert lat[CH["CP6"], k_lat] > 0.5e-6 and lat[CH["CP5"], k_lat] < -0.5e-6
    assert lat[CH["P4"], k_lat] > 0.5e-6 and lat[CH["P3"], k_lat] < -0.5e-6


def test_artifacts_blinks_muscle_line():
    params = dataclasses.replace(SEED001_DEFAULT, blink_rate_sequence_hz=0.5,
                                 muscle_rate_hz=0.2)
    raw, truth = simulate_seed001(np.random.default_rng(3), params, 1, return_truth=True)
    data = raw.get_data()
    assert truth.blink_s.size > 20 and truth.muscle_s.size > 5
    f, p = scipy.signal.welch(data, fs=256, nperseg=512)
    at50 = p[:, f == 50.0][:, 0]
    near = p[:, (f > 44) & (f < 48)].mean(1)
    assert np.median(at50 / near) > 10  # mains line
    # blinks: a frontal bump far larger than posterior
    b = truth.blink_s[(truth.blink_s > 1) & (truth.blink_s < raw.times[-1] - 1)]
    idx = (b * 256).astype(int)[:, None] + np.arange(10, 50)[None, :]
    fp = data[CH["Fp1"]][idx].mean(0).max()
    oz = np.abs(data[CH["Oz"]][idx].mean(0)).max()
    assert fp > 50e-6 and oz < fp / 10


def test_bipolar_montage_removes_eye_artifact_but_not_errp(quiet):
    _, _, X, y, t0 = quiet
    bip = BipolarMontage().fit(X)
    B = bip.transform(X)
    assert B.shape == (100, 15, 307) and bip.names_[0] == "C3-P3"
    np.testing.assert_allclose(B[:, 0], X[:, CH["C3"]] - X[:, CH["P3"]])
    t = t0 + np.arange(X.shape[2]) / 256
    k = int(np.argmin(np.abs(t - 0.32)))
    eye_raw = np.abs((X[y < 2].mean(0) - X[y > 2].mean(0))[CH["Fp1"], k])
    eye_bip = np.abs((B[y < 2].mean(0) - B[y > 2].mean(0))[:, k]).max()
    assert eye_bip < eye_raw / 5
    assert len(SEED001_BIPOLAR_PAIRS) == 15


def test_snr_scales_task_signals_only():
    loud = dataclasses.replace(QUIET, snr=2.0)
    a = simulate_seed001(np.random.default_rng(5), QUIET, 1).get_data()
    b = simulate_seed001(np.random.default_rng(5), loud, 1).get_data()
    zero = dataclasses.replace(QUIET, errp_amplitudes_uv=(0.0, 0.0, 0.0), lateral_uv=0.0)
    c = simulate_seed001(np.random.default_rng(5), zero, 1).get_data()
    np.testing.assert_allclose(b - c, 2.0 * (a - c), atol=1e-12)
    assert np.abs(a - c).max() > 1e-6


def test_subjects_and_sessions_vary_reproducibly():
    a = draw_subject_seed001(np.random.default_rng(1))
    assert a == draw_subject_seed001(np.random.default_rng(1)) != SEED001_DEFAULT
    assert 0.2 <= a.eog_latency_s <= 0.3
    s = draw_session(np.random.default_rng(2), a)
    assert s != a and s.eog_latency_s == a.eog_latency_s
    x1 = simulate_seed001(np.random.default_rng(4), a, 1).get_data()
    x2 = simulate_seed001(np.random.default_rng(4), a, 1).get_data()
    np.testing.assert_array_equal(x1, x2)


def test_faster_than_100x_real_time():
    simulate_seed001(np.random.default_rng(0), SEED001_DEFAULT, 1)
    t = time.perf_counter()
    raw = simulate_seed001(np.random.default_rng(1), SEED001_DEFAULT, 2)
    assert raw.times[-1] / (time.perf_counter() - t) > 100


def test_bad_input():
    with pytest.raises(InputError, match="eog_max_duration_s"):
        Seed001Params(eog_max_duration_s=0.5)
    with pytest.raises(InputError, match="eog_latency_s"):
        Seed001Params(eog_latency_s=0.35)
    with pytest.raises(InputError, match="rng"):
        simulate_seed001(0)
    with pytest.raises(InputError, match="n_runs"):
        simulate_seed001(np.random.default_rng(0), n_runs=0)
    raw = mne.io.RawArray(np.zeros((2, 100)), mne.create_info(["Cz", "Pz"], 256.0, "eeg"),
                          verbose="error")
    with pytest.raises(InputError, match="seed-001 event labels"):
        seed001_epochs(raw)
    with pytest.raises(InputError, match="XX"):
        BipolarMontage(("Cz", "Pz"), (("Cz", "XX"),)).fit(np.zeros((1, 2, 10)))
