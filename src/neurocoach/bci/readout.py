"""A fitted detector's last steps evaluated from the fitted attributes scikit-learn documents.

Every call of a scikit-learn estimator validates its input first (``check_array``, the
feature-name check through narwhals, the estimator's tags). For the live loop's one
window at a time that costs more than the arithmetic: on this project's 2-core machine,
with the caches cold as they are when a trial's last sample arrives, about 0.4-0.5 ms for
each of a ``StandardScaler``, an ``SVC`` and a ``LinearDiscriminantAnalysis`` on 8-112
features, against about 0.05 ms for the formulas below. scikit-learn has no call that
skips that validation (``assume_finite`` and ``skip_parameter_validation`` leave most of
it), so for the estimators our detectors end with, this module evaluates the formulas of
their documentation from their public fitted attributes:

- ``StandardScaler``: ``(X - mean_) / scale_`` (either part off with ``with_mean`` /
  ``with_std``);
- ``LinearDiscriminantAnalysis`` and ``LogisticRegression`` (whose decision function is
  scikit-learn's linear one): ``X @ coef_.T + intercept_``, the predicted class the
  positive score's (binary) or the largest score's; ``LinearDiscriminantAnalysis``'s
  binary probability is the logistic of that score;
- ``SVC`` with a numeric ``gamma`` and a ``linear``, ``poly``, ``rbf`` or ``sigmoid``
  kernel, two classes: ``dual_coef_ @ K(support_vectors_, x) + intercept_``, a score of
  0 or more predicting ``classes_[1]`` as libsvm does.

Only where the caller has declared its input checked, as the live loop does
(``sklearn.config_context(assume_finite=True)``, see
:func:`neurocoach.experiments.live.common.fast_checks`), and only for a 2-D ``X`` of the
width the estimator was fitted on. Anything else (another estimator or a subclass, a
multi-class SVC, ``gamma="scale"``, an unchecked or misshapen input) is called through
scikit-learn, with its validation and its errors. The values are scikit-learn's own: the
linear ones exactly (the same operations on the same arrays), the SVM's to the last few
bits of its C code's different order of summation (a label can differ within about
1e-10 of the boundary); ``tests/test_readout.py`` compares them with scikit-learn's calls
on many inputs.
"""

from __future__ import annotations

import numpy as np
import sklearn
from scipy.special import expit
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.linear_model import LogisticRegression
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

__all__ = ["decision_scores", "error_probability", "predict", "transform"]

_KERNELS = ("linear", "poly", "rbf", "sigmoid")


def _checked(estimator, X) -> bool:
    """The caller vouches for ``X`` (``assume_finite``) and it has the fitted width."""
    return (sklearn.get_config()["assume_finite"] and isinstance(X, np.ndarray)
            and X.ndim == 2 and X.shape[1] == getattr(estimator, "n_features_in_", -1))


def transform(step, X: np.ndarray) -> np.ndarray:
    """``step.transform(X)``; for a ``StandardScaler``, from its fitted attributes.

    Parameters
    ----------
    step : fitted transformer
        Any; a ``StandardScaler`` is evaluated here (where ``X`` is checked, see the
        module's docstring), anything else through its own ``transform``.
    X : ndarray, shape (n_samples, n_features) (a scaler) or what ``step`` takes

    Returns
    -------
    ndarray
        ``step.transform(X)``.
    """
    if type(step) is StandardScaler and _checked(step, X):
        if step.with_mean:
            X = X - step.mean_
        if step.with_std:
            X = X / step.scale_
        return X
    return step.transform(X)


def _svc_binary(final, X) -> bool:
    return (type(final) is SVC and final.kernel in _KERNELS and len(final.classes_) == 2
            and isinstance(final.gamma, (int, float)) and _checked(final, X))


def _kernel(final, X: np.ndarray) -> np.ndarray:
    """The kernel between the support vectors and ``X``, shape (n_support, n_samples)."""
    sv = final.support_vectors_
    if final.kernel == "rbf":
        d2 = (np.einsum("ij,ij->i", sv, sv)[:, None] - 2.0 * sv @ X.T
              + np.einsum("ij,ij->i", X, X)[None, :])
        return np.exp(-final.gamma * np.maximum(d2, 0.0))
    dot = sv @ X.T
    if final.kernel == "linear":
        return dot
    if final.kernel == "poly":
        return (final.gamma * dot + final.coef0) ** final.degree
    return np.tanh(final.gamma * dot + final.coef0)


def _linear(final, X) -> bool:
    return type(final) in (LinearDiscriminantAnalysis, LogisticRegression) and _checked(
        final, X)


def _linear_scores(final, X: np.ndarray) -> np.ndarray:
    coef = final.coef_
    scores = X @ (coef.T if coef.ndim == 2 else coef) + final.intercept_
    return scores.reshape(-1) if scores.ndim > 1 and scores.shape[1] == 1 else scores


def _svc_scores(final, X: np.ndarray) -> np.ndarray:
    return (final.dual_coef_ @ _kernel(final, X) + final.intercept_).reshape(-1)


def decision_scores(final, X: np.ndarray) -> np.ndarray:
    """``final.decision_function(X)``, from the fitted attributes where this module can.

    Parameters
    ----------
    final : fitted classifier
    X : ndarray, shape (n_samples, n_features)

    Returns
    -------
    ndarray, shape (n_samples,) (two classes) or (n_samples, n_classes)
    """
    if _linear(final, X):
        return _linear_scores(final, X)
    if _svc_binary(final, X):
        return _svc_scores(final, X)
    return final.decision_function(X)


def predict(final, X: np.ndarray) -> np.ndarray:
    """``final.predict(X)``, from the fitted attributes where this module can.

    Parameters
    ----------
    final : fitted classifier
    X : ndarray, shape (n_samples, n_features)

    Returns
    -------
    ndarray, shape (n_samples,)
        Labels from ``final.classes_``.
    """
    if _linear(final, X):
        scores = _linear_scores(final, X)
        index = (scores > 0).astype(int) if scores.ndim == 1 else scores.argmax(axis=1)
        return final.classes_.take(index)
    if _svc_binary(final, X):  # libsvm gives a score of exactly 0 to classes_[1]
        return final.classes_.take((_svc_scores(final, X) >= 0).astype(int))
    return final.predict(X)


def error_probability(final, X: np.ndarray) -> np.ndarray:
    """The probability of class 1 (an error), shape (n_samples,).

    ``predict_proba(X)[:, 1]`` where the classifier has it, else the logistic of its
    decision function (a score in (0, 1) that crosses 0.5 at the boundary), as
    :func:`neurocoach.bci.feedback.errp_probability` defines it.

    Parameters
    ----------
    final : fitted binary classifier
    X : ndarray, shape (n_samples, n_features)

    Returns
    -------
    ndarray, shape (n_samples,)
    """
    if type(final) is LinearDiscriminantAnalysis and len(final.classes_) == 2 and _checked(
            final, X):
        return expit(_linear_scores(final, X))  # its binary predict_proba
    # (an SVC's probability is its own Platt fit, only with probability=True)
    platt = type(final) is SVC and final.probability is True
    if hasattr(final, "predict_proba") and (platt or type(final) is not SVC):
        try:
            return final.predict_proba(X)[:, 1]
        except AttributeError:  # a classifier that exposes the name but refuses
            pass
    return 1.0 / (1.0 + np.exp(-decision_scores(final, X)))
