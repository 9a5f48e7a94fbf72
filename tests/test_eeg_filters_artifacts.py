"""Tests of filters, resampling, montages, ICA ocular removal, amplitude rejection and the
event-related features, each against an independent fact."""

from __future__ import annotations

import mne
import numpy as np
import pytest
import scipy.signal
from statsmodels.tsa.ar_model import AutoReg

from neurocoach._validate import InputError
from neurocoach.eeg.artifacts import OcularICA, reject_by_amplitude, remove_ocular_raw
from neurocoach.eeg.channel_selection import AnovaChannelSelector
from neurocoach.eeg.erp_features import TimeWindowSamples
from neurocoach.eeg.features import AAR
from neurocoach.eeg.filters import Bandpass, Notch, Resample, bandpass_raw, notch_raw

FS = 256.0


def _impulse_response(est, n=4096, at=2048):
    x = np.zeros((1, 1, n))
    x[0, 0, at] = 1.0
    return est.fit(x).transform(x)[0, 0]


def _gain_db(h, f):
    H = np.fft.rfft(h)
    freqs = np.fft.rfftfreq(h.size, 1 / FS)
    return 20 * np.log10(np.abs(np.interp(f, freqs, np.abs(H))))


def test_butterworth_band_edges_and_stop_bands_from_impulse_response():
    h = _impulse_response(Bandpass(0.5, 10.0, FS, causal=True), at=100)
    assert np.all(h[:100] == 0)  # causal: nothing before the impulse
    assert _gain_db(h, 0.5) == pytest.approx(-3.01, abs=0.3)
    assert _gain_db(h, 10.0) == pytest.approx(-3.01, abs=0.3)
    assert _gain_db(h, 3.0) > -0.5
    assert _gain_db(h, 0.05) < -30 and _gain_db(h, 40.0) < -40
    z = _impulse_response(Bandpass(0.5, 10.0, FS, causal=False))
    assert _gain_db(z, 10.0) == pytest.approx(-6.02, abs=0.5)  # squared magnitude
    assert int(np.argmax(np.abs(z))) == 2048  # zero phase: no delay
    np.testing.assert_allclose(z[2048 - 200:2048], z[2049:2049 + 200][::-1],
                               atol=1e-5 * np.abs(z).max())


def test_notch_removes_the_mains_only():
    h = _impulse_response(Notch(50.0, FS, harmonics=True), at=10)
    assert _gain_db(h, 50.0) < -30 and _gain_db(h, 100.0) < -30
    assert _gain_db(h, 40.0) > -0.5 and _gain_db(h, 10.0) > -0.1


def test_raw_level_notch_and_bandpass():
    t = np.arange(int(20 * FS)) / FS
    x = np.vstack([np.sin(2 * np.pi * 50 * t) + np.sin(2 * np.pi * 5 * t)]) * 1e-5
    raw = mne.io.RawArray(x, mne.create_info(["Cz"], FS, "eeg"), verbose="error")
    raw.info["line_freq"] = 50.0
    y = notch_raw(raw).get_data()[0, 1000:-1000]
    f, p = scipy.signal.welch(y, FS, nperseg=1024)
    assert p[f == 50].item() < 1e-4 * p[f == 5].item()
    b = bandpass_raw(raw, 0.5, 10.0, causal=True).get_data()[0, 2000:]
    f, p = scipy.signal.welch(b, FS, nperseg=1024)
    assert p[f == 50].item() < 1e-6 * p[f == 5].item()
    with pytest.raises(InputError, match="line_freq"):
        raw.info["line_freq"] = None
        notch_raw(raw)


def test_resample_against_sampled_sine():
    t = np.arange(512) / FS
    x = np.sin(2 * np.pi * 3 * t)[None, None, :]
    poly = Resample(FS, 64.0, "poly").fit(x).transform(x)[0, 0]
    dec = Resample(FS, 64.0).fit(x).transform(x)[0, 0]
    t64 = np.arange(128) / 64
    np.testing.assert_allclose(dec, np.sin(2 * np.pi * 3 * t64), atol=1e-12)
    np.testing.assert_allclose(poly[10:-10], np.sin(2 * np.pi * 3 * t64)[10:-10], atol=0.01)
    with pytest.raises(InputError, match="integer"):
        Resample(FS, 100.0).fit(x)


def test_time_window_samples_at_64_hz():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(4, 3, 307))
    est = TimeWindowSamples(FS, epoch_tmin_s=-51 / FS).fit(X)
    out = est.transform(X)
    assert out.shape == (4, 3 * 36) == (4, est.n_features_out_)
    times = -51 / FS + np.arange(307) / FS
    start = int(np.argmin(np.abs(times - 0.15)))  # 0.15 s is not on the 256 Hz grid
    idx = start + 4 * np.arange(36)
    assert abs(times[idx[0]] - 0.15) <= 0.5 / FS and times[idx[-1]] <= 0.7
    assert times[idx[-1]] + 1 / 64 > 0.7
    np.testing.assert_array_equal(out.reshape(4, 3, 36), X[:, :, idx])
    with pytest.raises(InputError, match="window"):
        TimeWindowSamples(FS, epoch_tmin_s=0.3).fit(X)


def test_aar_final_estimate_converges_to_statsmodels_ar7():
    poles = np.r_[0.8 * np.exp(2j * np.pi * 10 / FS * np.r_[1, -1]),
                  0.6 * np.exp(2j * np.pi * 50 / FS * np.r_[1, -1]), -0.5,
                  0.6 * np.exp(2j * np.pi * 90 / FS * np.r_[1, -1])]
    true = -np.poly(poles).real[1:]
    rng = np.random.default_rng(1)
    y = scipy.signal.lfilter([1.0], np.r_[1.0, -true], rng.standard_normal((4, 12500)),
                             axis=1)[:, 500:]
    feats = AAR(order=7, update_coefficient=0.001).fit_transform(y[:, None, :])
    for row, f in zip(y, feats, strict=True):
        ref = AutoReg(row, lags=7, trend="n").fit().params  # statsmodels, lags a_1..a_7
        np.testing.assert_allclose(f, ref, atol=0.06)  # random-walk noise ~ sqrt(UC)
        np.testing.assert_allclose(ref, true, atol=0.05)
    np.testing.assert_allclose(feats.mean(0), true, atol=0.045)
    assert AAR().get_params() == {"order": 7, "update_coefficient": 0.0085, "summary": "last"}


def _eye_epochs(n=120, seed=0):
    """8 channels: brain noise plus an ocular source strongest at Fp1/Fp2."""
    rng = np.random.default_rng(seed)
    names = ["Fp1", "Fp2", "F3", "F4", "C3", "C4", "P3", "P4"]
    topo = np.array([1.0, 0.9, 0.5, 0.45, 0.1, 0.1, 0.02, 0.02])
    T = 128
    eye = np.zeros((n, T))
    for k in range(n):  # a step of random sign and onset
        eye[k, rng.integers(20, 90):] = rng.choice([-1, 1]) * rng.uniform(50, 100)
    brain = rng.normal(0, 10, (n, 8, T))
    mixing = np.linalg.qr(rng.normal(size=(8, 8)))[0] + np.eye(8)
    X = (np.einsum("ij,njt->nit", mixing, brain) + topo[None, :, None] * eye[:, None, :]) * 1e-6
    return X, names, eye


def test_ocular_ica_fitted_on_training_epochs_removes_the_eye():
    X, names, eye = _eye_epochs()
    ica = OcularICA(names, 128.0, eog_proxies=("Fp1", "Fp2"), random_state=0).fit(X[:80])
    assert ica.ica_.exclude
    clean = ica.transform(X[80:])
    before = np.corrcoef(X[80:, 0].ravel(), eye[80:].ravel())[0, 1]
    after = np.corrcoef(clean[:, 0].ravel(), eye[80:].ravel())[0, 1]
    assert before > 0.8 and abs(after) < 0.3
    with pytest.raises(InputError, match="EOG proxy 'Fpz'"):
        OcularICA(names, 128.0, eog_proxies=("Fpz",)).fit(X)
    raw = mne.io.RawArray(np.transpose(X, (1, 0, 2)).reshape(8, -1),
                          mne.create_info(names, 128.0, "eeg"), verbose="error")
    cleaned, excluded = remove_ocular_raw(raw, ("Fp1",))
    assert excluded and cleaned.get_data().shape == raw.get_data().shape


def test_amplitude_rejection_reports_what_it_drops():
    rng = np.random.default_rng(2)
    X = rng.normal(0, 5e-6, (20, 3, 100))
    y = np.r_[np.zeros(10, int), np.ones(10, int)]
    X[3, 1, 50] += 300e-6
    X[15, 2, 10] -= 250e-6
    X[15, 1, 10] -= 250e-6
    Xk, yk, rep = reject_by_amplitude(X, y, ["Fz", "Cz", "Pz"], 100.0)
    assert rep.dropped == [3, 15] and rep.n_kept == 18 == Xk.shape[0] == yk.size
    assert rep.by_channel == {"Cz": 2, "Pz": 1} and rep.by_class == {"0": 1, "1": 1}
    assert "rejected 2 of 20" in rep.summary()
    with pytest.raises(InputError, match="leaves 0 epochs of class 1"):
        reject_by_amplitude(X + (y == 1)[:, None, None] * np.linspace(0, 1e-3, 100), y,
                            ["a", "b", "c"], 100.0)


def test_anova_channel_selector_finds_the_informative_channel():
    rng = np.random.default_rng(3)
    X = rng.normal(size=(60, 5, 40))
    y = np.r_[np.zeros(30, int), np.ones(30, int)]
    X[y == 1, 3, 10:30] += 1.5
    sel = AnovaChannelSelector(n_channels=1).fit(X, y)
    assert sel.selected_.tolist() == [3] and sel.transform(X).shape == (60, 1, 40)
    with pytest.raises(InputError, match="needs at least two"):
        AnovaChannelSelector(n_channels=1).fit(X, np.zeros(60))


def test_template_positions_are_added_only_where_a_recording_has_none():
    from neurocoach.eeg.montages import with_template_positions

    bare = mne.create_info(["Fz", "CZ", "pz", "EOG-left"], 256.0, "eeg")  # an EDF's names
    placed = with_template_positions(bare)
    assert placed is not bare
    locs = {ch["ch_name"]: ch["loc"][:3] for ch in placed["chs"]}
    assert all(np.any(locs[name] != 0) for name in ("Fz", "CZ", "pz"))  # case ignored
    assert not np.any(np.nan_to_num(locs["EOG-left"]))  # unknown: left unplaced
    assert with_template_positions(placed) is placed  # positions kept as they are
    assert with_template_positions(mne.create_info(["X1", "X2"], 256.0, "eeg")) is None
