"""Tests of the seed-000 ERD/ERS and ErrP detectors (neurocoach.eeg.detectors).

Measured on the default simulated person, 400 trials (58 % perceived failures, as in
the paper), 5-fold CV (the numbers these tests pin down and the module docstring
reports):

=======================  ========  ===========  ===========
detector                 accuracy  sensitivity  specificity
=======================  ========  ===========  ===========
ERD/ERS, paper           0.53      0.28         0.78
ERD/ERS, ERD_VARIANT     0.72      0.72         0.72
ErrP, paper (8-30 Hz)    0.52      0.52         0.51
ErrP, 1-10 Hz variant    0.50      0.52         0.47
=======================  ========  ===========  ===========

(ErrP chance level: 0.54, the share of the majority class.)
"""

from __future__ import annotations

import logging

import numpy as np
import pytest
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.exceptions import NotFittedError
from sklearn.metrics import confusion_matrix
from sklearn.pipeline import Pipeline

from neurocoach._validate import InputError
from neurocoach.eeg.detectors import (
    ERD_VARIANT,
    ERRP_BAND_VARIANT_HZ,
    cross_validate_detector,
    erd_epochs,
    errp_epochs,
    errp_window,
    make_detector_pair,
    make_erd_detector,
    make_errp_detector,
    rbf_gamma,
    sensitivity_specificity,
)
from neurocoach.eeg.features import WaveletEnergy
from neurocoach.eeg.simulate import (
    TYPICAL_BLINK_UV,
    EEGSimulatorParams,
    phase_slices,
    simulate_trials,
)

logger = logging.getLogger(__name__)
N_TRIALS = 400


@pytest.fixture(scope="module")
def session():
    rng = np.random.default_rng(0)
    errp = rng.random(N_TRIALS) < 0.58
    trials = simulate_trials(np.ones(N_TRIALS, bool), errp, rng)
    return trials, errp


@pytest.fixture(scope="module")
def erd_data(session):
    return erd_epochs(session[0])


@pytest.fixture(scope="module")
def errp_data(session):
    return errp_epochs(*session)


def _cv(pipeline, X, y, seed=100):
    return cross_validate_detector(pipeline, X, y, n_splits=5, rng=np.random.default_rng(seed))


def test_epoch_helpers(session, erd_data, errp_data):
    trials, errp = session
    X, y = erd_data
    assert X.shape == (2 * N_TRIALS, 7, 200)
    np.testing.assert_array_equal(y, np.r_[np.ones(N_TRIALS), np.zeros(N_TRIALS)])
    np.testing.assert_array_equal(X[:N_TRIALS], trials[:, :, 200:400])
    np.testing.assert_array_equal(X[N_TRIALS:], trials[:, :, 0:200])
    Xr, yr = errp_data
    assert Xr.shape == (N_TRIALS, 7, 560)  # up to the end of the flight window
    np.testing.assert_array_equal(yr, errp.astype(int))
    assert errp_window() == (400, 560)
    assert errp_window() == (phase_slices()["flight"].start, phase_slices()["flight"].stop)


def test_erd_detectors(erd_data):
    X, y = erd_data
    paper = _cv(make_erd_detector(), X, y)
    variant = _cv(make_erd_detector(**ERD_VARIANT), X, y)
    logger.info("ERD paper %s", {k: paper[k] for k in ("accuracy", "sensitivity", "specificity")})
    logger.info("ERD variant %s", {k: variant[k] for k in ("accuracy", "sensitivity",
                                                          "specificity")})
    assert paper["n_epochs"] == variant["n_epochs"] == 2 * N_TRIALS
    # our variant sees the ERD: clearly above chance, balanced errors
    assert variant["accuracy"] > 0.7
    assert variant["sensitivity"] > 0.65 and variant["specificity"] > 0.65
    # documented finding: the paper's scale-free energy shares (D4, D5) barely see an
    # ERD that lowers mu and beta together; if this changes, update the docstrings
    assert 0.45 < paper["accuracy"] < 0.65
    assert variant["accuracy"] > paper["accuracy"] + 0.1


def test_errp_detectors_paper_band_and_variant_band(errp_data):
    X, y = errp_data
    chance = max(y.mean(), 1 - y.mean())
    for band in ((8.0, 30.0), ERRP_BAND_VARIANT_HZ):
        r = _cv(make_errp_detector(band_hz=band), X, y)
        logger.info("ErrP %s Hz: %s (chance %.3f)", band,
                    {k: r[k] for k in ("accuracy", "sensitivity", "specificity")}, chance)
        assert r["n_epochs"] == N_TRIALS and r["n_positive"] == y.sum()
        # documented finding: AAR shape features cannot see a few-microvolt ErrP
        assert 0.35 < r["accuracy"] < 0.65


def test_shuffled_labels_score_near_chance(erd_data):
    X, y = erd_data
    shuffled = np.random.default_rng(7).permutation(y)
    r = _cv(make_erd_detector(**ERD_VARIANT), X, shuffled)
    assert abs(r["accuracy"] - 0.5) < 0.07


def test_sensitivity_specificity_agree_with_confusion_matrix(erd_data):
    X, y = erd_data
    r = _cv(make_erd_detector(**ERD_VARIANT), X, y)
    tn, fp, fn, tp = confusion_matrix(y, r["y_pred"], labels=[0, 1]).ravel()
    assert r["sensitivity"] == pytest.approx(tp / (tp + fn))
    assert r["specificity"] == pytest.approx(tn / (tn + fp))
    assert np.mean(r["fold_accuracy"]) == pytest.approx(r["accuracy"])
    assert len(r["fold_accuracy"]) == 5
    rng = np.random.default_rng(1)
    a, b = rng.integers(0, 2, 50), rng.integers(0, 2, 50)
    tn, fp, fn, tp = confusion_matrix(a, b).ravel()
    assert sensitivity_specificity(a, b) == pytest.approx((tp / (tp + fn), tn / (tn + fp)))


class _FitSpy(TransformerMixin, BaseEstimator):
    """Pass-through that records how many epochs each fit saw."""

    seen: list[int] = []

    def fit(self, X, y=None):
        type(self).seen.append(len(X))
        self.fitted_ = True
        return self

    def transform(self, X):
        return X


def test_every_fold_refits_a_clone_on_its_training_part(erd_data):
    X, y = erd_data
    _FitSpy.seen = []
    pipe = make_erd_detector()
    pipe.steps.insert(0, ("spy", _FitSpy()))
    _cv(pipe, X, y)
    assert _FitSpy.seen == [len(y) * 4 // 5] * 5
    with pytest.raises(NotFittedError):  # the pipeline passed in stays unfitted
        pipe.predict(X[:2])


def test_pipelines_follow_the_paper_and_the_estimator_contract():
    erd = make_erd_detector()
    assert isinstance(erd, Pipeline)
    assert [n for n, _ in erd.steps] == ["car", "bandpass", "pick", "features", "scale",
                                         "svm"]
    svm = erd.named_steps["svm"]
    assert svm.kernel == "rbf" and svm.C == 0.5
    assert svm.gamma == pytest.approx(1 / (2 * 0.75**2)) == rbf_gamma(0.75)
    assert erd.named_steps["pick"].indices == [0, 1, 2, 3]  # C3, C4, P3, P4
    bp = erd.named_steps["bandpass"]
    assert (bp.l_freq_hz, bp.h_freq_hz, bp.order, bp.causal) == (8.0, 30.0, 5, True)
    assert isinstance(erd.named_steps["features"], WaveletEnergy)
    assert erd.named_steps["features"].details == (4, 5)

    errp = make_errp_detector()
    assert [n for n, _ in errp.steps] == ["car", "bandpass", "pick", "window", "features",
                                          "scale", "svm"]
    svm = errp.named_steps["svm"]
    assert (svm.kernel, svm.C, svm.degree, svm.gamma, svm.coef0) == ("poly", 1.0, 3, "scale", 1.0)
    assert errp.named_steps["pick"].indices == [4, 5, 6]  # Fz, Cz, Pz
    assert errp.named_steps["features"].order == 7
    assert errp.named_steps["window"].get_params() == {"start_sample": 400,
                                                       "stop_sample": 560}
    for pipe in (erd, errp):
        c = clone(pipe)
        assert c.get_params().keys() == pipe.get_params().keys()
        assert c.set_params(svm__C=2.0) is c and c.named_steps["svm"].C == 2.0
        assert pipe.named_steps["svm"].C != 2.0


def test_the_blink_ica_sits_after_the_common_average_and_finds_the_blinks():
    """Issue 24 item 2: seed 000's eye-blink ICA as an option of both pairs."""
    for name in ("paper", "ours"):
        erd, errp = make_detector_pair(name, ocular_ica=True)
        for pipe in (erd, errp):
            names = [n for n, _ in pipe.steps]
            assert names.index("ocular_ica") == (names.index("car") + 1 if "car" in names
                                                 else 0)
        assert "ocular_ica" not in dict(make_detector_pair(name)[1].steps)
    rng = np.random.default_rng(2)
    n = 120
    errp_labels = rng.random(n) < 0.5
    blinking = EEGSimulatorParams(blink_uv=TYPICAL_BLINK_UV)
    trials = simulate_trials(np.ones(n, bool), errp_labels, rng, blinking)
    X, y = errp_epochs(trials, errp_labels)
    _, errp = make_detector_pair("paper", ocular_ica=True)
    errp.fit(X, y)
    ica = errp.named_steps["ocular_ica"].ica_
    assert len(ica.exclude) >= 1  # the blink component, found by its correlation with Fz
    assert errp.predict(X).shape == (n,)


def test_bad_input_raises_input_error(erd_data):
    X, y = erd_data
    with pytest.raises(InputError, match="rng"):
        cross_validate_detector(make_erd_detector(), X, y, rng=0)
    with pytest.raises(InputError, match="n_splits"):
        cross_validate_detector(make_erd_detector(), X[:6], np.r_[np.ones(3), np.zeros(3)],
                                rng=np.random.default_rng(0))
    with pytest.raises(InputError, match="picks"):
        make_erd_detector(picks=("C3", "T7"))
    with pytest.raises(InputError, match="band_hz"):
        make_errp_detector(band_hz=(10.0, 5.0))
    with pytest.raises(InputError, match="sigma"):
        make_erd_detector(sigma=0.0)
    with pytest.raises(InputError, match="trials must have shape"):
        erd_epochs(X)
    with pytest.raises(InputError, match="equal length"):
        erd_epochs(np.zeros((2, 7, 670)), EEGSimulatorParams(fixation_s=0.9))
