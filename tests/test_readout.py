"""The detectors' last steps from their fitted attributes equal scikit-learn's own calls."""

from __future__ import annotations

import inspect

import numpy as np
import pytest
import sklearn
from numpy.testing import assert_allclose, assert_array_equal
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.linear_model import LogisticRegression
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier

from neurocoach.bci import readout
from neurocoach.eeg import (
    artifacts,
    channel_selection,
    erp_features,
    features,
    filters,
    montages,
    preprocess,
    sklearn_adapter,
)


@pytest.fixture(autouse=True)
def checked_inputs():
    """The live loop's declaration that its windows are checked (``fast_checks``)."""
    with sklearn.config_context(assume_finite=True):
        yield


def _data(n_classes: int, n_features: int = 12, n: int = 200, seed: int = 0):
    rng = np.random.default_rng(seed)
    y = np.arange(n) % n_classes
    X = rng.normal(size=(n, n_features)) + 0.8 * y[:, None] * rng.normal(size=n_features)
    X_new = rng.normal(size=(300, n_features)) * 1.5
    return X, y, X_new


def _refuse(estimator, *names):
    """Make ``names`` raise on ``estimator``: the readout must not call them."""
    def refused(*args, **kwargs):
        raise AssertionError("scikit-learn's call was used")
    for name in names:
        setattr(estimator, name, refused)


@pytest.mark.parametrize("with_mean, with_std", [(True, True), (False, True),
                                                 (True, False), (False, False)])
def test_scaler_is_sklearns_transform(with_mean, with_std):
    X, y, X_new = _data(2)
    scaler = StandardScaler(with_mean=with_mean, with_std=with_std).fit(X)
    expected = scaler.transform(X_new)
    _refuse(scaler, "transform")
    assert_array_equal(readout.transform(scaler, X_new), expected)


@pytest.mark.parametrize("make", [
    lambda: LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto"),
    lambda: LinearDiscriminantAnalysis(),
    lambda: LogisticRegression(max_iter=500),
])
@pytest.mark.parametrize("n_classes", [2, 5])
def test_linear_classifiers_are_sklearns(make, n_classes):
    X, y, X_new = _data(n_classes)
    clf = make().fit(X, y + 10)  # labels that are not indices
    scores, labels = clf.decision_function(X_new), clf.predict(X_new)
    probability = clf.predict_proba(X_new)[:, 1]
    if n_classes == 2:
        assert_array_equal(readout.error_probability(clf, X_new), probability)
    _refuse(clf, "decision_function", "predict")
    assert_array_equal(readout.decision_scores(clf, X_new), scores)
    assert_array_equal(readout.predict(clf, X_new), labels)
    if n_classes == 2 and isinstance(clf, LinearDiscriminantAnalysis):  # computed here
        _refuse(clf, "predict_proba")
        assert_array_equal(readout.error_probability(clf, X_new), probability)


@pytest.mark.parametrize("kernel", ["rbf", "poly", "linear", "sigmoid"])
def test_binary_svm_is_sklearns(kernel):
    X, y, X_new = _data(2)
    params = {"coef0": 0.5} if kernel in ("poly", "sigmoid") else {}
    clf = SVC(kernel=kernel, C=0.5, gamma=0.05, degree=3, **params).fit(X, y + 3)
    scores, labels = clf.decision_function(X_new), clf.predict(X_new)
    _refuse(clf, "decision_function", "predict", "predict_proba")
    got = readout.decision_scores(clf, X_new)
    assert_allclose(got, scores, rtol=1e-10, atol=1e-12)  # libsvm sums in its own order
    assert np.any(scores > 0) and np.any(scores < 0)
    clear = np.abs(scores) > 1e-9
    assert_array_equal(readout.predict(clf, X_new)[clear], labels[clear])
    assert_allclose(readout.error_probability(clf, X_new), 1.0 / (1.0 + np.exp(-scores)),
                    rtol=1e-10)


def test_what_it_does_not_know_goes_through_sklearn():
    X, y, X_new = _data(2)
    tree = DecisionTreeClassifier(random_state=0).fit(X, y)
    assert_array_equal(readout.predict(tree, X_new), tree.predict(X_new))
    assert_array_equal(readout.error_probability(tree, X_new), tree.predict_proba(X_new)[:, 1])
    with pytest.warns(FutureWarning):  # SVC's own Platt scaling, deprecated in 1.9
        probabilistic = SVC(probability=True, gamma=0.05, random_state=0).fit(X, y)
    assert_array_equal(readout.error_probability(probabilistic, X_new),
                       probabilistic.predict_proba(X_new)[:, 1])
    for clf in (SVC(gamma="scale").fit(X, y), SVC(gamma=0.05).fit(*_data(3)[:2])):
        calls = []
        original = clf.decision_function
        clf.decision_function = lambda Z, f=original: calls.append(1) or f(Z)
        readout.decision_scores(clf, X_new[:, :X.shape[1]])
        assert calls == [1]  # scikit-learn's own call


def test_a_subclass_goes_through_sklearn():
    class Mine(SVC):
        pass

    X, y, X_new = _data(2)
    clf = Mine(gamma=0.05).fit(X, y)
    calls = []
    original = clf.decision_function
    clf.decision_function = lambda Z: calls.append(1) or original(Z)
    readout.decision_scores(clf, X_new)
    readout.error_probability(clf, X_new)
    assert calls == [1, 1]


@pytest.mark.parametrize("make", [lambda: SVC(gamma=0.05), LinearDiscriminantAnalysis,
                                  StandardScaler])
def test_unchecked_or_misshapen_input_meets_sklearns_errors(make):
    X, y, X_new = _data(2)
    est = make().fit(X, y)
    call = readout.transform if isinstance(est, StandardScaler) else readout.predict
    bad = X_new.copy()
    bad[0, 0] = np.inf  # (a scaler lets NaN through, as missing values)
    with sklearn.config_context(assume_finite=False), pytest.raises(ValueError,
                                                                   match="infinity"):
        call(est, bad)
    with pytest.raises(ValueError, match="features"):
        call(est, X_new[:, :5])


def test_no_transformer_of_ours_is_wrapped_by_set_output():
    modules = (artifacts, channel_selection, erp_features, features, filters, montages,
               preprocess, sklearn_adapter)
    classes = {c for m in modules for _, c in inspect.getmembers(m, inspect.isclass)
               if c.__module__.startswith("neurocoach") and hasattr(c, "transform")}
    assert len(classes) >= 15
    for cls in classes:
        assert not hasattr(cls.transform, "__wrapped__"), cls.__name__
