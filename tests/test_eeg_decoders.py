"""Tests of the decoders, the leak-free evaluation, persistence and the estimator contract.

Estimators that take 3-D epochs go through the documented 2-D adapter
(:class:`neurocoach.eeg.sklearn_adapter.Epochs2D`); the last test asserts that the
scikit-learn checks actually ran.
"""

from __future__ import annotations

import datetime

import numpy as np
import pytest
import skops.io
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.linear_model import LogisticRegression
from sklearn.metrics import confusion_matrix, roc_auc_score
from sklearn.pipeline import make_pipeline
from sklearn.utils.estimator_checks import parametrize_with_checks
from threadpoolctl import threadpool_limits

from neurocoach._validate import InputError
from neurocoach.eeg.channel_selection import AnovaChannelSelector
from neurocoach.eeg.decoders import (
    CLASSIFIERS,
    SVM_GRID,
    CascadeForwardNet,
    FunctionalTree,
    make_classifier,
    make_xdawn_ts_lr,
    svm_from_grid,
)
from neurocoach.eeg.erp_features import Flatten, TimeWindowSamples
from neurocoach.eeg.evaluation import cross_validate, permutation_test, wilson_interval
from neurocoach.eeg.features import AAR
from neurocoach.eeg.filters import Bandpass, Notch, Resample
from neurocoach.eeg.persistence import load_detector, save_detector
from neurocoach.eeg.sklearn_adapter import Epochs2D
from neurocoach.experiments.decode.reported import SEED001_CONFUSION, derived_accuracies

RAN: list[str] = []


@pytest.fixture(autouse=True)
def _one_blas_thread():  # many tiny fits: one BLAS thread is several times faster
    with threadpool_limits(limits=1, user_api="blas"):
        yield


_WEIGHTS = ("leaf models are L-BFGS fits (tol 1e-4): weighted and repeated samples agree "
            "to the optimiser's tolerance, not to the check's 1e-7")
_SHORT = "AAR(1) needs at least 3 samples per epoch; the check's data has 1-2 features"


def _expected(est):
    if isinstance(est, FunctionalTree):
        return {"check_sample_weight_equivalence_on_dense_data": _WEIGHTS}
    if isinstance(est, Epochs2D) and isinstance(est.estimator, AAR):
        return {c: _SHORT for c in (
            "check_estimators_overwrite_params", "check_estimators_fit_returns_self",
            "check_readonly_memmap_input", "check_fit2d_1feature", "check_fit_idempotent",
            "check_fit_check_is_fitted", "check_n_features_in")}
    if isinstance(est, Epochs2D) and isinstance(est.estimator, TimeWindowSamples):
        return {"check_fit2d_1feature": "a one-sample epoch cannot hold the window"}
    return {}


@parametrize_with_checks(
    [FunctionalTree(max_iter=50), CascadeForwardNet(hidden=2, max_iter=8),
     Epochs2D(Bandpass(1.0, 10.0, 100.0)), Epochs2D(Notch(50.0, 200.0)),
     Epochs2D(Resample(2.0, 1.0, "poly")), Epochs2D(Resample(2.0, 1.0)),
     Epochs2D(AAR(order=1)), Epochs2D(Flatten()),
     Epochs2D(TimeWindowSamples(1.0, 0.0, 0.0, 1.0, 1.0)),
     Epochs2D(AnovaChannelSelector(n_channels=1))],
    expected_failed_checks=_expected)
def test_sklearn_estimator_checks(estimator, check):
    check(estimator)
    RAN.append(type(getattr(estimator, "estimator", estimator)).__name__)


def test_the_estimator_checks_ran():
    # each of the 10 estimators was put through at least 35 checks
    names = {n: RAN.count(n) for n in set(RAN)}
    assert set(names) == {"FunctionalTree", "CascadeForwardNet", "Bandpass", "Notch",
                          "Resample", "AAR", "Flatten", "TimeWindowSamples",
                          "AnovaChannelSelector"}
    assert min(names.values()) >= 35 and names["Resample"] >= 80


def _blobs(n=200, d=6, seed=0, shift=1.0):
    rng = np.random.default_rng(seed)
    y = np.r_[np.zeros(n // 2, int), np.ones(n - n // 2, int)]
    X = rng.normal(size=(n, d))
    X[:, 0] += shift * (2 * y - 1)
    return X, y


def test_every_classifier_learns_a_separable_problem():
    X, y = _blobs(shift=2.5)
    for name in CLASSIFIERS:
        est = make_classifier(name, sigma=2.0) if name == "svm_rbf" else make_classifier(name)
        acc = est.fit(X[::2], y[::2]).score(X[1::2], y[1::2])
        assert acc > 0.85, name


def test_cascade_net_needs_its_hidden_layer_for_xor_and_its_direct_link_for_lines():
    rng = np.random.default_rng(1)
    X = rng.uniform(-1, 1, (240, 2))
    y = ((X[:, 0] > 0) ^ (X[:, 1] > 0)).astype(int)
    assert CascadeForwardNet(hidden=8, alpha=1e-4).fit(X, y).score(X, y) > 0.9
    assert LogisticRegression().fit(X, y).score(X, y) < 0.75  # no line separates XOR
    lin = (X[:, 0] + X[:, 1] > 0).astype(int)
    net = CascadeForwardNet(hidden=1, alpha=1e-4).fit(X, lin)
    assert net.score(X, lin) > 0.97 and np.abs(net.coefs_["V"]).sum() > 1.0


def test_functional_tree_beats_its_parts_on_piecewise_linear_data():
    rng = np.random.default_rng(2)
    X = rng.uniform(-1, 1, (600, 2))
    y = np.where(X[:, 0] < 0, X[:, 1] > 0.6, X[:, 1] > -0.6).astype(int)
    ft = FunctionalTree(max_depth=1, C=100.0).fit(X[:400], y[:400]).score(X[400:], y[400:])
    lr = LogisticRegression().fit(X[:400], y[:400]).score(X[400:], y[400:])
    assert ft > 0.95 and lr < ft - 0.05
    boosted = make_classifier("adaboost_ft", n_estimators=10).fit(X[:400], y[:400])
    assert boosted.score(X[400:], y[400:]) > 0.9


def test_svm_grid_is_table_iii_and_sigma_maps_to_gamma():
    assert SVM_GRID["rbf"] == {"C": (0.5, 1.0, 5.0), "sigma": (0.01, 0.75, 1.0, 2.0)}
    assert SVM_GRID["poly"]["degree"] == (1, 2, 3, 4)
    assert svm_from_grid("rbf", 0.5, 2.0)[-1].gamma == pytest.approx(1 / 8)
    svc = svm_from_grid("poly", 5.0, 3)[-1]
    assert (svc.degree, svc.gamma, svc.coef0, svc.C) == (3, 1.0, 1.0, 5.0)


def test_metrics_agree_with_sklearn_and_intervals_cover():
    X, y = _blobs(shift=0.8)
    r = cross_validate(make_classifier("lda"), X, y, n_splits=5, rng=np.random.default_rng(0))
    tn, fp, fn, tp = confusion_matrix(y, r.y_pred).ravel()
    assert r.sensitivity == pytest.approx(tp / (tp + fn))
    assert r.specificity == pytest.approx(tn / (tn + fp))
    assert r.balanced_accuracy == pytest.approx((r.sensitivity + r.specificity) / 2)
    assert r.auc == pytest.approx(roc_auc_score(y, r.y_score))
    assert r.ci95[0] < np.mean(r.y_pred == y) < r.ci95[1]
    assert r.ci95_auc[0] < r.auc < r.ci95_auc[1]
    np.testing.assert_allclose(np.sum(r.confusion, axis=1), 100.0)
    assert wilson_interval(50, 100) == pytest.approx((0.4038, 0.5962), abs=1e-4)


class _Spy(TransformerMixin, BaseEstimator):
    seen: list[set] = []

    def fit(self, X, y=None):
        type(self).seen.append({tuple(row) for row in np.round(X, 12)})
        self.fitted_ = True
        return self

    def transform(self, X):
        return X


def test_nothing_is_fitted_on_a_test_fold_and_groups_are_left_out():
    X, y = _blobs(n=60)
    groups = np.repeat(["a", "b", "c"], 20)
    rng = np.random.default_rng(5)
    y = rng.permutation(y)
    _Spy.seen = []
    r = cross_validate(make_pipeline(_Spy(), LogisticRegression()), X, y, cv="subject",
                       groups=groups, rng=np.random.default_rng(0))
    assert r.n_splits == 3 and len(_Spy.seen) == 3
    for g, seen in zip("abc", _Spy.seen, strict=True):
        test_rows = {tuple(row) for row in np.round(X[groups == g], 12)}
        assert not seen & test_rows and len(seen) == 40


def test_permutation_test_shows_chance():
    X, y = _blobs(shift=1.5)
    res = permutation_test(make_classifier("lda"), X, y, n_permutations=8,
                           rng=np.random.default_rng(0))
    assert res["score"] > 0.8 and abs(res["chance"] - 0.5) < 0.1
    assert res["p_value"] == pytest.approx(1 / 9)


def test_evaluation_bad_input():
    X, y = _blobs(n=20)
    with pytest.raises(InputError, match="one class only"):
        cross_validate(make_classifier("lda"), X, np.zeros(20), rng=np.random.default_rng(0))
    with pytest.raises(InputError, match="fewer than the 10 folds"):
        cross_validate(make_classifier("lda"), X, y, n_splits=10 + 1 - 1,
                       rng=np.random.default_rng(0)) if (y.sum() > 10) else \
            cross_validate(make_classifier("lda"), X[:14], np.r_[np.zeros(7), np.ones(7)],
                           n_splits=10, rng=np.random.default_rng(0))
    Xn = X.copy()
    Xn[4, 2] = np.nan
    with pytest.raises(InputError, match="epoch 4"):
        cross_validate(make_classifier("lda"), Xn, y, rng=np.random.default_rng(0))
    with pytest.raises(InputError, match="two subjects"):
        cross_validate(make_classifier("lda"), X, y, cv="subject", groups=np.zeros(20),
                       rng=np.random.default_rng(0))


def test_xdawn_tangent_space_decodes_an_evoked_response():
    rng = np.random.default_rng(3)
    n, ch, T = 120, 6, 64
    y = np.r_[np.zeros(60, int), np.ones(60, int)]
    X = rng.normal(size=(n, ch, T))
    wave = np.exp(-0.5 * ((np.arange(T) - 30) / 5) ** 2)
    X[y == 1] += 1.2 * np.linspace(1, 0.2, ch)[None, :, None] * wave
    r = cross_validate(make_xdawn_ts_lr(2), X, y, n_splits=5, rng=np.random.default_rng(0))
    assert r.auc > 0.9


def test_seed001_derived_accuracies_reproduce_the_paper_text():
    p1, p2 = derived_accuracies(SEED001_CONFUSION["P1"]), derived_accuracies(
        SEED001_CONFUSION["P2"])
    assert p1["large"] == pytest.approx(0.7208, abs=1e-4)
    assert p1["small"] == pytest.approx(0.6833, abs=1e-4)
    assert p2["large"] == pytest.approx(0.6042, abs=1e-4)
    assert p2["small"] == pytest.approx(0.6083, abs=1e-4)
    assert p1["left_vs_right"] == pytest.approx(0.90625, abs=1e-4)  # "over 90 %"
    assert p2["left_vs_right"] == pytest.approx(0.85, abs=1e-3)


def test_persistence_round_trip_and_refusals(tmp_path):
    rng = np.random.default_rng(4)
    X = rng.normal(size=(40, 3, 300))
    y = np.r_[np.zeros(20, int), np.ones(20, int)]
    X[y == 1, :, 100:150] += 0.5
    pipe = make_pipeline(Bandpass(0.5, 10.0, 256.0), TimeWindowSamples(256.0, -0.2),
                         make_classifier("lda_shrinkage")).fit(X, y)
    path = save_detector(tmp_path / "errp", pipe, channels=["Fz", "Cz", "Pz"], sfreq_hz=256.0,
                         filters={"band_hz": [0.5, 10.0], "kind": "butter", "order": 4})
    assert path.suffix == ".skops"
    model, header = load_detector(path, channels=["Fz", "Cz", "Pz"], sfreq_hz=256.0)
    np.testing.assert_array_equal(model.predict(X), pipe.predict(X))
    assert header["filters"]["order"] == 4 and header["versions"]["neurocoach"]
    with pytest.raises(InputError, match="missing \\['Pz'\\]"):
        load_detector(path, channels=["Fz", "Cz", "Oz"])
    with pytest.raises(InputError, match="Resample the data to 256 Hz"):
        load_detector(path, sfreq_hz=512.0)
    with pytest.raises(InputError, match="never overwritten"):
        save_detector(path, pipe, channels=["Fz"], sfreq_hz=256.0)
    evil = tmp_path / "evil.skops"
    skops.io.dump({"header": "{}", "model": datetime.timedelta(days=1)}, evil)
    with pytest.raises(InputError, match="refusing to load"):
        load_detector(evil)


def test_nested_svm_grid_is_not_optimistic_on_noise():
    # the best of 24 grid cells, each cross-validated, overstates what an SVM tuned on
    # the training folds reaches on the test folds; nested CV does not
    from neurocoach.eeg.decoders import SVM_GRID, make_svm_grid_search, svm_from_grid
    from neurocoach.eeg.evaluation import cross_validate

    rng = np.random.default_rng(4)
    X, y = rng.normal(size=(90, 5)), np.arange(90) % 2
    search = make_svm_grid_search().fit(X, y)
    assert len(search.cv_results_["params"]) == 24
    best_cell = max(
        cross_validate(svm_from_grid(k, C, v), X, y, n_splits=5, bootstrap=False,
                       rng=np.random.default_rng(0)).accuracy
        for k, axes in SVM_GRID.items() for C in axes["C"]
        for v in axes["sigma" if k == "rbf" else "degree"])
    nested = cross_validate(make_svm_grid_search(), X, y, n_splits=5, bootstrap=False,
                            rng=np.random.default_rng(0)).accuracy
    assert best_cell > nested + 0.05
    assert 0.3 < nested < 0.65
