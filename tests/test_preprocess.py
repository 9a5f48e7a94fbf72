"""Tests of neurocoach.eeg.preprocess.

The transformers take 3-D epochs ``(n_epochs, n_channels, n_times)``; sklearn's
``parametrize_with_checks`` feeds 2-D ``(n_samples, n_features)`` data, which this
convention cannot read unambiguously, so the estimator contract is checked by hand:
clone, get_params/set_params, fit returns self, NotFittedError before fit.
"""

from __future__ import annotations

import mne
import numpy as np
import pytest
import scipy.signal
import sklearn
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from neurocoach._validate import InputError
from neurocoach.eeg.preprocess import (
    DEFAULT_RIPPLE_DB,
    ChebyshevBandpass,
    CommonAverageReference,
    PickChannels,
    TimeWindow,
    apply_sos,
    chebyshev_bandpass_sos,
    common_average_reference,
)

RNG = np.random.default_rng(0)
X = RNG.normal(scale=20e-6, size=(4, 7, 200)) + 5e-6  # volts, with an offset


def test_car_has_zero_channel_mean_and_matches_mne():
    y = common_average_reference(X)
    assert y.shape == X.shape
    np.testing.assert_allclose(y.mean(axis=1), 0.0, atol=1e-20)
    info = mne.create_info(7, 200.0, "eeg")
    raw = mne.io.RawArray(X[0].copy(), info, verbose="error")  # MNE may not copy
    raw.set_eeg_reference("average", projection=False, verbose="error")
    np.testing.assert_allclose(y[0], raw.get_data(), rtol=0, atol=1e-18)
    t = CommonAverageReference().fit(X)
    np.testing.assert_array_equal(t.transform(X), y)


def test_sos_design_is_chebyshev_type_1():
    sos = chebyshev_bandpass_sos(8, 30, 200, order=5, ripple_db=DEFAULT_RIPPLE_DB)
    assert sos.shape == (5, 6)  # band-pass of order 5: 10 poles in 5 sections
    ref = scipy.signal.cheby1(5, DEFAULT_RIPPLE_DB, [8, 30], "bandpass", fs=200,
                              output="sos")
    np.testing.assert_allclose(sos, ref)


def test_frequency_response():
    sos = chebyshev_bandpass_sos(8, 30, 200)
    f, h = scipy.signal.sosfreqz(sos, worN=np.array([2.0, 8.0, 20.0, 30.0, 60.0]), fs=200)
    db = 20 * np.log10(np.abs(h))
    assert -DEFAULT_RIPPLE_DB - 0.01 <= db[2] <= 0.01  # 20 Hz: ~0 dB (within ripple)
    assert db[0] < -60  # 2 Hz: strongly attenuated
    assert db[4] < -30  # 60 Hz
    np.testing.assert_allclose(db[[1, 3]], -DEFAULT_RIPPLE_DB, atol=0.01)  # band edges
    # pass band ripple never exceeds the design ripple
    f, h = scipy.signal.sosfreqz(sos, worN=np.linspace(8.5, 29.5, 200), fs=200)
    db = 20 * np.log10(np.abs(h))
    assert db.max() <= 1e-6 and db.min() >= -DEFAULT_RIPPLE_DB - 1e-6


@pytest.mark.parametrize("initial_state", ["zero", "step"])
def test_causal_filter_equals_scipy_sosfilt(initial_state):
    t = ChebyshevBandpass(initial_state=initial_state).fit(X)
    y = t.transform(X)
    sos = scipy.signal.cheby1(5, DEFAULT_RIPPLE_DB, [8, 30], "bandpass", fs=200,
                              output="sos")
    for i in range(X.shape[0]):
        for c in range(X.shape[1]):
            if initial_state == "zero":
                ref = scipy.signal.sosfilt(sos, X[i, c])
            else:
                ref = scipy.signal.sosfilt(sos, X[i, c],
                                           zi=scipy.signal.sosfilt_zi(sos) * X[i, c, 0])[0]
            np.testing.assert_allclose(y[i, c], ref, rtol=1e-10, atol=1e-20)


def test_zero_phase_filter_equals_scipy_sosfiltfilt():
    t = ChebyshevBandpass(causal=False).fit(X)
    ref = scipy.signal.sosfiltfilt(t.sos_, X, axis=-1)
    np.testing.assert_allclose(t.transform(X), ref, rtol=1e-10, atol=1e-20)


def test_causal_filter_ignores_future_samples():
    t = ChebyshevBandpass().fit(X)
    changed = X.copy()
    changed[:, :, 150:] += 1e-3
    np.testing.assert_array_equal(t.transform(X)[:, :, :150],
                                  t.transform(changed)[:, :, :150])


def test_step_start_removes_offset_transient():
    offset = np.full((1, 1, 200), 50e-6)  # a constant: the band-pass output should be 0
    y_zero = apply_sos(chebyshev_bandpass_sos(8, 30, 200), offset, initial_state="zero")
    y_step = apply_sos(chebyshev_bandpass_sos(8, 30, 200), offset, initial_state="step")
    assert np.abs(y_zero).max() > 1e-6
    assert np.abs(y_step).max() < 1e-12


def test_pick_channels_and_time_window():
    p = PickChannels([5, 0]).fit(X)
    np.testing.assert_array_equal(p.transform(X), X[:, [5, 0], :])
    w = TimeWindow(20, 120).fit(X)
    np.testing.assert_array_equal(w.transform(X), X[:, :, 20:120])
    assert TimeWindow(50).fit_transform(X).shape == (4, 7, 150)


@pytest.mark.parametrize(
    "est",
    [CommonAverageReference(), ChebyshevBandpass(l_freq_hz=1.0, h_freq_hz=10.0),
     PickChannels((1, 2)), TimeWindow(10, 100)],
    ids=lambda e: type(e).__name__,
)
def test_estimator_contract_by_hand(est):
    params = est.get_params()
    c = clone(est)
    assert c.get_params() == params and c is not est
    with pytest.raises(NotFittedError):
        c.transform(X)
    assert c.fit(X) is c
    fitted = [k for k in vars(c) if k.endswith("_") and not k.startswith("_")]
    assert fitted, "learned state must end in '_'"
    assert not any(k.endswith("_") for k in vars(clone(c)))  # clone drops fitted state
    out = c.transform(X)
    assert out.ndim == 3 and out.shape[0] == X.shape[0]
    np.testing.assert_array_equal(c.fit_transform(X), out)
    assert c.set_params(**params) is c


def test_the_finiteness_scan_follows_sklearns_assume_finite():
    bad = X.copy()
    bad[0, 0, 5] = np.nan
    fitted = CommonAverageReference().fit(X)
    with pytest.raises(InputError, match="finite"):
        fitted.transform(bad)
    with sklearn.config_context(assume_finite=True):  # the live loop's checked windows
        assert np.isnan(fitted.transform(bad)[0]).any()
        with pytest.raises(InputError, match="finite"):  # fit always looks
            CommonAverageReference().fit(bad)


def test_bad_input_raises_input_error():
    with pytest.raises(InputError, match="epochs"):
        CommonAverageReference().fit(X[0])
    with pytest.raises(InputError, match="finite"):
        CommonAverageReference().fit(np.full((1, 2, 3), np.nan))
    with pytest.raises(InputError, match="channels"):
        CommonAverageReference().fit(X).transform(X[:, :3])
    with pytest.raises(InputError, match="h_freq_hz"):
        ChebyshevBandpass(h_freq_hz=150.0).fit(X)
    with pytest.raises(InputError, match="l_freq_hz"):
        ChebyshevBandpass(l_freq_hz=-1.0).fit(X)
    with pytest.raises(InputError, match="order"):
        ChebyshevBandpass(order=0).fit(X)
    with pytest.raises(InputError, match="initial_state"):
        ChebyshevBandpass(initial_state="warm").fit(X)
    with pytest.raises(InputError, match="samples"):
        ChebyshevBandpass(causal=False).fit(X[:, :, :20]).transform(X[:, :, :20])
    with pytest.raises(InputError, match="indices"):
        PickChannels([9]).fit(X)
    with pytest.raises(InputError, match="stop_sample"):
        TimeWindow(10, 500).fit(X)
    with pytest.raises(InputError, match="samples per epoch"):
        TimeWindow(10, 100).fit(X).transform(X[:, :, :150])
