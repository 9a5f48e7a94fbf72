"""Tests of neurocoach.eeg.features (wavelet energies, AAR by Kalman filter).

Both transformers take 3-D epochs, so sklearn's ``parametrize_with_checks`` (2-D input)
does not apply; the estimator contract is checked by hand (see test_preprocess.py).
"""

from __future__ import annotations

import numpy as np
import pytest
import pywt
import scipy.linalg
import scipy.signal
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from neurocoach._validate import InputError
from neurocoach.eeg.features import (
    AARFeatures,
    WaveletEnergy,
    aar_kalman,
    wavelet_energy_percent,
)

# the direct pywt reference calls warn that 5 levels exceed the boundary-free maximum
pytestmark = pytest.mark.filterwarnings("ignore:Level value of:UserWarning")

RNG = np.random.default_rng(0)
X = RNG.normal(scale=10e-6, size=(5, 3, 200))


def _ar_process(coef: np.ndarray, n_series: int, n_times: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    e = rng.standard_normal((n_series, n_times + 500))
    return scipy.signal.lfilter([1.0], np.r_[1.0, -coef], e, axis=1)[:, 500:]


def _yule_walker(y: np.ndarray, p: int) -> np.ndarray:
    y = y - y.mean()
    r = np.array([y[: y.size - k] @ y[k:] for k in range(p + 1)]) / y.size
    return scipy.linalg.solve_toeplitz(r[:p], r[1 : p + 1])


def _least_squares(y: np.ndarray, p: int) -> np.ndarray:
    lags = np.stack([y[p - k - 1 : y.size - k - 1] for k in range(p)], axis=1)
    return np.linalg.lstsq(lags, y[p:], rcond=None)[0]


# ------------------------------------------------------------------------------ wavelets


def test_wavelet_energy_matches_direct_pywt():
    est = WaveletEnergy(wavelet="db4", level=5, details=(4, 5), mode="periodization")
    out = est.fit_transform(X)
    assert out.shape == (5, 3 * 2)
    for i in range(X.shape[0]):
        for c in range(X.shape[1]):
            coeffs = pywt.wavedec(X[i, c], "db4", mode="periodization", level=5)
            e = np.array([np.sum(a**2) for a in coeffs])  # [A5, D5, D4, D3, D2, D1]
            pct = 100 * e / e.sum()
            np.testing.assert_allclose(out[i, 2 * c : 2 * c + 2], [pct[2], pct[1]])
    assert np.all(out >= 0)
    assert np.all(out.reshape(5, 3, 2).sum(-1) <= 100)


def test_all_levels_sum_to_100_and_periodization_keeps_energy():
    pct = wavelet_energy_percent(X, "db4", 4, "periodization")
    assert pct.shape == (5, 3, 5)
    np.testing.assert_allclose(pct.sum(-1), 100.0)
    x = RNG.normal(size=256)  # power-of-two length: exactly orthogonal
    coeffs = pywt.wavedec(x, "db4", mode="periodization", level=4)
    assert sum(np.sum(a**2) for a in coeffs) == pytest.approx(np.sum(x**2))
    out = WaveletEnergy(details=(1, 2, 3, 4, 5)).fit_transform(X)
    assert np.all(out.reshape(5, 3, 5).sum(-1) <= 100 + 1e-9)


def test_wavelet_log_energy_and_coefficients_options():
    log = WaveletEnergy(details=(3, 4), output="log_energy").fit_transform(X)
    coeffs = pywt.wavedec(X[2, 1], "db4", mode="periodization", level=5)
    np.testing.assert_allclose(log[2, 2:4], [np.log10(np.sum(coeffs[3] ** 2)),
                                             np.log10(np.sum(coeffs[2] ** 2))])
    est = WaveletEnergy(include_coefficients=True).fit(X)
    out = est.transform(X)
    n_coef = coeffs[2].size + coeffs[1].size  # D4 then D5
    assert est.n_coefficients_ == n_coef
    assert out.shape == (5, 3 * (2 + n_coef)) == (5, est.n_features_out_)
    per_ch = out.reshape(5, 3, 2 + n_coef)
    np.testing.assert_allclose(per_ch[2, 1, 2:], np.r_[coeffs[2], coeffs[1]])


def test_wavelet_percentages_are_scale_free_but_log_energies_are_not():
    a = WaveletEnergy().fit_transform(X)
    np.testing.assert_allclose(WaveletEnergy().fit_transform(0.5 * X), a)
    b = WaveletEnergy(output="log_energy").fit_transform(X)
    np.testing.assert_allclose(WaveletEnergy(output="log_energy").fit_transform(0.5 * X),
                               b + np.log10(0.25))


# ------------------------------------------------------------------------------ AAR


def test_aar_recovers_stationary_ar2():
    true = np.array([1.3, -0.8])
    y = _ar_process(true, 4, 4000, seed=1)
    a = aar_kalman(y, order=2, update_coefficient=0.001)
    est = a[:, 2000:].mean(axis=1)
    np.testing.assert_allclose(est, np.broadcast_to(true, est.shape), atol=0.05)
    for row, e in zip(y, est, strict=True):  # independent estimates agree
        np.testing.assert_allclose(e, _yule_walker(row, 2), atol=0.05)
        np.testing.assert_allclose(e, _least_squares(row, 2), atol=0.05)


def test_aar_recovers_stationary_ar7():
    poles = np.r_[0.8 * np.exp(2j * np.pi * 10 / 200 * np.r_[1, -1]),
                  0.6 * np.exp(2j * np.pi * 25 / 200 * np.r_[1, -1]),
                  -0.5,
                  0.5 * np.exp(2j * np.pi * 60 / 200 * np.r_[1, -1])]
    true = -np.poly(poles).real[1:]
    y = _ar_process(true, 4, 4000, seed=2)
    a = aar_kalman(y, order=7, update_coefficient=0.0005)
    est = a[:, 2000:].mean(axis=1)
    np.testing.assert_allclose(est.mean(0), true, atol=0.06)
    for row, e in zip(y, est, strict=True):
        np.testing.assert_allclose(e, _least_squares(row, 7), atol=0.1)
        np.testing.assert_allclose(e, _yule_walker(row, 7), atol=0.1)


def test_aar_tracks_a_change():
    first = _ar_process(np.array([0.9]), 3, 1500, seed=3)
    second = _ar_process(np.array([-0.5]), 3, 1500, seed=4)
    y = np.concatenate([first, second], axis=1)
    a = aar_kalman(y, order=1, update_coefficient=0.02)[:, :, 0]
    assert np.all(np.abs(a[:, 1000:1500].mean(1) - 0.9) < 0.1)
    assert np.all(np.abs(a[:, 2500:].mean(1) + 0.5) < 0.15)


def test_aar_features_layout_and_scale_invariance():
    est = AARFeatures(order=7).fit(X)
    out = est.transform(X)
    assert out.shape == (5, 3 * 7) == (5, est.n_features_out_)
    a = aar_kalman(X[:, 1, :], 7, 0.0085)  # channel 1 of every epoch
    np.testing.assert_allclose(out[:, 7:14], a[:, 100:, :].mean(axis=1))
    last = AARFeatures(summary="last").fit_transform(X)
    np.testing.assert_allclose(last[:, 7:14], a[:, -1, :])
    np.testing.assert_allclose(AARFeatures().fit_transform(X * 1e6), out, atol=1e-9)


# ------------------------------------------------------------------------------ contract


@pytest.mark.parametrize("est", [WaveletEnergy(), AARFeatures(order=3)],
                         ids=lambda e: type(e).__name__)
def test_estimator_contract_by_hand(est):
    params = est.get_params()
    c = clone(est)
    assert c.get_params() == params
    with pytest.raises(NotFittedError):
        c.transform(X)
    assert c.fit(X) is c
    assert any(k.endswith("_") for k in vars(c))
    assert not any(k.endswith("_") for k in vars(clone(c)))
    out = c.transform(X)
    assert out.ndim == 2 and out.shape == (5, c.n_features_out_)
    assert c.set_params(**params) is c


def test_bad_input_raises_input_error():
    with pytest.raises(InputError, match="wavelet"):
        WaveletEnergy(wavelet="nope").fit(X)
    with pytest.raises(InputError, match="details"):
        WaveletEnergy(details=(6,)).fit(X)
    with pytest.raises(InputError, match="output"):
        WaveletEnergy(output="dB").fit(X)
    with pytest.raises(InputError, match="samples per epoch"):
        WaveletEnergy().fit(X).transform(X[:, :, :100])
    with pytest.raises(InputError, match="update_coefficient"):
        AARFeatures(update_coefficient=1.5).fit(X)
    with pytest.raises(InputError, match="summary"):
        AARFeatures(summary="median").fit(X)
    with pytest.raises(InputError, match="needs more than"):
        AARFeatures(order=7).fit(X[:, :, :10])
    with pytest.raises(InputError, match="epochs"):
        AARFeatures().fit(X[0])
