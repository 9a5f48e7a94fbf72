"""The classifiers seed 000 (Tables II-III) and seed 001 (section II.D) compare.

All are scikit-learn classifiers on 2-D features ``(n_samples, n_features)``;
:func:`make_classifier` builds them by name (a :class:`~sklearn.preprocessing.StandardScaler`
first, fitted on the training fold inside the pipeline).

=================  ===========================================================================
name               estimator
=================  ===========================================================================
``lda``            :class:`~sklearn.discriminant_analysis.LinearDiscriminantAnalysis` (SVD)
``lda_shrinkage``  LDA with Ledoit-Wolf shrinkage (ours; stable when features ~ samples)
``qda``            QDA with ``reg_param=0.1`` (plain QDA is singular when a class has fewer
                   trials than features, as seed 001's 540 features do)
``ff_bpnn``        feed-forward back-propagation net: ``MLPClassifier`` (scikit-learn),
                   10 tanh hidden units (MATLAB ``patternnet``'s default size), L-BFGS
``cf_bpnn``        cascade-forward back-propagation net (:class:`CascadeForwardNet`): the same
                   hidden layer plus direct input-to-output weights (MATLAB
                   ``cascadeforwardnet``), L-BFGS on cross-entropy
``naive_bayes``    :class:`~sklearn.naive_bayes.GaussianNB`
``svm_linear``     :class:`~sklearn.svm.SVC` linear kernel
``svm_rbf``        SVC, ``exp(-|x-x'|^2 / (2 sigma^2))``, i.e. ``gamma = 1 / (2 sigma^2)``
``svm_poly``       SVC, ``(x.x' + 1)^d``, i.e. ``gamma=1, coef0=1, degree=d``: the kernel as
                   seed 000 writes it, in the Table II/III benchmark; the loop's ErrP
                   detector (:func:`~neurocoach.eeg.detectors.make_errp_detector`) scales
                   it, ``(x.x' / n_features + 1)^d`` on standardised features, and its
                   tables say ``poly SVM (g 1/n)``
``adaboost_ft``    AdaBoost (SAMME) over :class:`FunctionalTree` (seed 001)
``logreg``         :class:`~sklearn.linear_model.LogisticRegression`
=================  ===========================================================================

Functional trees (Gama 2004) put linear models in the nodes and leaves of a decision
tree. No maintained Python implementation exists; :class:`FunctionalTree` is the
"FT-Leaves" variant: a shallow CART tree (scikit-learn) with a logistic regression
fitted on the samples of each leaf (a constant where a leaf holds one class). It
keeps what makes FT a good weak learner for boosting (piecewise-linear decision
surface, accepts sample weights) and drops Gama's oblique inner-node splits and its
pruning by the leaves' error; that is our substitute, not Gama's algorithm.

:data:`SVM_GRID` is seed 000's Table III: C in {0.5, 1, 5}; RBF sigma in
{0.01, 0.75, 1, 2}; polynomial degree d in {1, 2, 3, 4}.
"""

from __future__ import annotations

import logging

import numpy as np
import scipy.optimize
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.discriminant_analysis import (
    LinearDiscriminantAnalysis,
    QuadraticDiscriminantAnalysis,
)
from sklearn.ensemble import AdaBoostClassifier
from sklearn.feature_selection import f_classif
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.neural_network import MLPClassifier
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC
from sklearn.tree import DecisionTreeClassifier
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import (
    _check_sample_weight,
    check_is_fitted,
    validate_data,
)
from threadpoolctl import threadpool_limits

from neurocoach._validate import check_float, check_option

__all__ = [
    "CLASSIFIERS",
    "SVM_GRID",
    "FunctionalTree",
    "CascadeForwardNet",
    "make_classifier",
    "make_xdawn_ts_lr",
    "make_svm_grid_search",
    "svm_from_grid",
]

logger = logging.getLogger(__name__)

CLASSIFIERS: tuple[str, ...] = ("lda", "lda_shrinkage", "qda", "ff_bpnn", "cf_bpnn",
                                "naive_bayes", "svm_linear", "svm_rbf", "svm_poly",
                                "adaboost_ft", "logreg")
"""Names accepted by :func:`make_classifier`."""

SVM_GRID: dict[str, dict[str, tuple[float, ...]]] = {
    "rbf": {"C": (0.5, 1.0, 5.0), "sigma": (0.01, 0.75, 1.0, 2.0)},
    "poly": {"C": (0.5, 1.0, 5.0), "degree": (1, 2, 3, 4)},
}
"""Seed 000's Table III grid."""


class FunctionalTree(ClassifierMixin, BaseEstimator):
    """Shallow decision tree with a logistic regression in every leaf (FT-Leaves).

    Parameters
    ----------
    max_depth : int
        Depth of the CART tree (default 1: a stump whose two leaves are linear models).
    min_weight_fraction_leaf : float
        Smallest share of the total sample weight in a leaf (weights, not counts, so
        that a weight of 2 means the same as a repeated sample, as boosting needs).
    C : float
        Inverse L2 penalty of the leaf models.
    max_iter : int
        L-BFGS iterations of the leaf models.
    n_leaf_features : int or None
        Each leaf model uses the ``n_leaf_features`` features with the largest ANOVA F
        among that leaf's samples (None: all). Gama's leaves are SimpleLogistic models,
        which also pick few attributes; this keeps a boosted ensemble fast on seed
        001's 540 features.

    Attributes
    ----------
    classes_ : ndarray
    tree_model_ : DecisionTreeClassifier
    leaf_models_ : dict of int to (ndarray, LogisticRegression) or int
        Per leaf id: the feature indices and the model, or the encoded class of a pure
        leaf.
    """

    def __init__(self, max_depth: int = 1, min_weight_fraction_leaf: float = 0.05,
                 C: float = 1.0, max_iter: int = 200, n_leaf_features: int | None = 10
                 ) -> None:
        self.max_depth = max_depth
        self.min_weight_fraction_leaf = min_weight_fraction_leaf
        self.C = C
        self.max_iter = max_iter
        self.n_leaf_features = n_leaf_features

    def fit(self, X, y, sample_weight=None) -> FunctionalTree:
        """Fit the tree, then one logistic regression per leaf; returns ``self``."""
        X, y = validate_data(self, X, y)
        check_classification_targets(y)
        sw = _check_sample_weight(sample_weight, X)
        self.classes_, y_enc = np.unique(y, return_inverse=True)
        self.tree_model_ = DecisionTreeClassifier(
            max_depth=self.max_depth, min_weight_fraction_leaf=self.min_weight_fraction_leaf,
            random_state=0).fit(X, y_enc, sample_weight=sw)
        leaves = self.tree_model_.apply(X)
        self.leaf_models_ = {}
        for leaf in np.unique(leaves):
            m = leaves == leaf
            present = np.unique(y_enc[m & (sw > 0)])
            if present.size >= 2:
                cols = np.arange(X.shape[1])
                if self.n_leaf_features is not None and self.n_leaf_features < X.shape[1]:
                    with np.errstate(divide="ignore", invalid="ignore"):
                        f, _ = f_classif(X[m], y_enc[m])
                    cols = np.sort(np.argsort(-np.nan_to_num(f, nan=0.0),
                                              kind="stable")[: self.n_leaf_features])
                lr = LogisticRegression(C=self.C, max_iter=self.max_iter)
                lr.fit(X[m][:, cols], y_enc[m], sample_weight=sw[m])
                self.leaf_models_[int(leaf)] = (cols, lr)
            else:
                vals = present if present.size else np.unique(y_enc[m])
                self.leaf_models_[int(leaf)] = int(vals[0])
        iters = [int(np.max(m[1].n_iter_)) for m in self.leaf_models_.values()
                 if not isinstance(m, int)]
        self.n_iter_ = max(iters) if iters else 0
        return self

    def predict_proba(self, X) -> np.ndarray:
        """Class probabilities, shape (n_samples, n_classes)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        leaves = self.tree_model_.apply(X)
        out = np.zeros((X.shape[0], self.classes_.size))
        for leaf, model in self.leaf_models_.items():
            m = leaves == leaf
            if not m.any():
                continue
            if isinstance(model, int):
                out[m, model] = 1.0
            else:
                cols, lr = model
                out[np.ix_(m, lr.classes_)] = lr.predict_proba(X[m][:, cols])
        return out

    def predict(self, X) -> np.ndarray:
        """Most probable class."""
        proba = self.predict_proba(X)
        return self.classes_[np.argmax(proba, axis=1)]


class CascadeForwardNet(ClassifierMixin, BaseEstimator):
    """Cascade-forward network: one tanh hidden layer plus direct input-output weights.

    ``p(y | x) = softmax(W2 tanh(W1 x + b1) + V x + b2)``; trained by back-propagated
    gradients of the L2-penalised cross-entropy with L-BFGS (scipy).

    Parameters
    ----------
    hidden : int
        Hidden units (default 10).
    alpha : float
        L2 penalty on all weights (not biases), per sample.
    max_iter : int
        L-BFGS iterations.
    random_state : int
        Seed of the initial weights.

    Attributes
    ----------
    classes_ : ndarray
    coefs_ : dict of str to ndarray
        ``W1 (n_features, hidden)``, ``b1``, ``W2 (hidden, n_classes)``,
        ``V (n_features, n_classes)``, ``b2``.
    """

    def __init__(self, hidden: int = 10, alpha: float = 1e-3, max_iter: int = 300,
                 random_state: int = 0) -> None:
        self.hidden = hidden
        self.alpha = alpha
        self.max_iter = max_iter
        self.random_state = random_state

    def _shapes(self, d: int, k: int) -> list[tuple[str, tuple[int, ...]]]:
        h = self.hidden
        return [("W1", (d, h)), ("b1", (h,)), ("W2", (h, k)), ("V", (d, k)), ("b2", (k,))]

    def _unpack(self, theta: np.ndarray, d: int, k: int) -> dict[str, np.ndarray]:
        out, i = {}, 0
        for name, shape in self._shapes(d, k):
            n = int(np.prod(shape))
            out[name] = theta[i : i + n].reshape(shape)
            i += n
        return out

    @staticmethod
    def _forward(p: dict[str, np.ndarray], X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        H = np.tanh(X @ p["W1"] + p["b1"])
        Z = H @ p["W2"] + X @ p["V"] + p["b2"]
        Z -= Z.max(axis=1, keepdims=True)
        P = np.exp(Z)
        P /= P.sum(axis=1, keepdims=True)
        return H, P

    def fit(self, X, y) -> CascadeForwardNet:
        """Train by L-BFGS; returns ``self``."""
        X, y = validate_data(self, X, y)
        check_classification_targets(y)
        self.classes_, y_enc = np.unique(y, return_inverse=True)
        n, d = X.shape
        k = max(self.classes_.size, 2)
        Y = np.eye(k)[y_enc]
        alpha = check_float("alpha", self.alpha, min_value=0.0)
        rng = np.random.default_rng(self.random_state)
        shapes = self._shapes(d, k)
        theta0 = np.concatenate([
            (rng.normal(0, 1 / np.sqrt(max(shape[0], 1)), size=shape) if name != "b1"
             and name != "b2" else np.zeros(shape)).ravel() for name, shape in shapes])

        def loss(theta: np.ndarray) -> tuple[float, np.ndarray]:
            p = self._unpack(theta, d, k)
            H, P = self._forward(p, X)
            ce = -np.sum(Y * np.log(np.clip(P, 1e-300, None))) / n
            reg = 0.5 * alpha * sum(np.sum(p[w] ** 2) for w in ("W1", "W2", "V"))
            G = (P - Y) / n  # dL/dZ
            dH = (G @ p["W2"].T) * (1 - H**2)
            grads = {"W1": X.T @ dH + alpha * p["W1"], "b1": dH.sum(0),
                     "W2": H.T @ G + alpha * p["W2"], "V": X.T @ G + alpha * p["V"],
                     "b2": G.sum(0)}
            return ce + reg, np.concatenate([grads[name].ravel() for name, _ in shapes])

        # small matrices: one BLAS thread is several times faster than many
        with threadpool_limits(limits=1, user_api="blas"):
            res = scipy.optimize.minimize(loss, theta0, jac=True, method="L-BFGS-B",
                                          options={"maxiter": int(self.max_iter)})
        self.coefs_ = {k_: v.copy() for k_, v in self._unpack(res.x, d, k).items()}
        self.n_iter_ = int(res.nit)
        return self

    def predict_proba(self, X) -> np.ndarray:
        """Class probabilities, shape (n_samples, n_classes)."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        _, P = self._forward(self.coefs_, X)
        if self.classes_.size == 1:
            return np.ones((X.shape[0], 1))
        return P

    def predict(self, X) -> np.ndarray:
        """Most probable class."""
        proba = self.predict_proba(X)
        return self.classes_[np.argmax(proba, axis=1)]


def make_classifier(name: str, *, C: float = 1.0, sigma: float = 1.0, degree: int = 3,
                    n_estimators: int = 30, random_state: int = 0) -> Pipeline:
    """A standardising pipeline ending in the named classifier.

    Parameters
    ----------
    name : str
        One of :data:`CLASSIFIERS`.
    C : float
        SVM / logistic penalty.
    sigma : float
        RBF width on standardised features (``gamma = 1 / (2 sigma^2)``).
    degree : int
        Polynomial degree.
    n_estimators : int
        AdaBoost rounds.
    random_state : int
        Seed of the stochastic learners.

    Returns
    -------
    sklearn.pipeline.Pipeline
        ``StandardScaler`` then the classifier; input ``(n_samples, n_features)``.
    """
    check_option("classifier", name, CLASSIFIERS)
    C = check_float("C", C, min_value=0.0, min_inclusive=False)
    if name == "lda":
        clf = LinearDiscriminantAnalysis()
    elif name == "lda_shrinkage":
        clf = LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto")
    elif name == "qda":
        clf = QuadraticDiscriminantAnalysis(reg_param=0.1)
    elif name == "ff_bpnn":
        clf = MLPClassifier(hidden_layer_sizes=(10,), activation="tanh", solver="lbfgs",
                            alpha=1e-3, max_iter=300, random_state=random_state)
    elif name == "cf_bpnn":
        clf = CascadeForwardNet(hidden=10, alpha=1e-3, max_iter=300,
                                random_state=random_state)
    elif name == "naive_bayes":
        clf = GaussianNB()
    elif name == "svm_linear":
        clf = SVC(kernel="linear", C=C)
    elif name == "svm_rbf":
        sigma = check_float("sigma", sigma, min_value=0.0, min_inclusive=False)
        clf = SVC(kernel="rbf", C=C, gamma=1.0 / (2.0 * sigma**2))
    elif name == "svm_poly":
        clf = SVC(kernel="poly", C=C, degree=int(degree), gamma=1.0, coef0=1.0)
    elif name == "adaboost_ft":
        clf = AdaBoostClassifier(estimator=FunctionalTree(), n_estimators=n_estimators,
                                 random_state=random_state)
    else:
        clf = LogisticRegression(C=C, max_iter=1000)
    return make_pipeline(StandardScaler(), clf)


def svm_from_grid(kernel: str, C: float, param: float) -> Pipeline:
    """One cell of :data:`SVM_GRID`: ``param`` is sigma (RBF) or the degree (poly)."""
    check_option("kernel", kernel, tuple(SVM_GRID))
    if kernel == "rbf":
        return make_classifier("svm_rbf", C=C, sigma=param)
    return make_classifier("svm_poly", C=C, degree=int(param))


def make_svm_grid_search(inner_splits: int = 3, random_state: int = 0):
    """An SVM whose Table III cell is chosen by an inner CV on the training data.

    Cross-validating this estimator is *nested* CV: every outer training fold runs
    its own :class:`~sklearn.model_selection.GridSearchCV` (stratified
    ``inner_splits``-fold, accuracy) over all 24 cells of :data:`SVM_GRID` and refits
    the winner, so the outer test fold never takes part in the choice. Reporting the
    best cell of the plain grid instead is optimistic by the maximum over 24 noisy
    estimates.
    """
    from sklearn.model_selection import GridSearchCV, StratifiedKFold

    cells = [svm_from_grid(kernel, C, v) for kernel, axes in SVM_GRID.items()
             for C in axes["C"] for v in axes["sigma" if kernel == "rbf" else "degree"]]
    return GridSearchCV(Pipeline([("svm", cells[0])]), {"svm": cells},
                        cv=StratifiedKFold(inner_splits, shuffle=True,
                                           random_state=random_state),
                        scoring="accuracy", n_jobs=1)


def make_xdawn_ts_lr(nfilter: int = 4, C: float = 1.0) -> Pipeline:
    """xDAWN covariances + tangent space + logistic regression, on epochs.

    The approach of the 2015 Kaggle ErrP challenge's winners (Barachant & Congedo),
    without their channel selection, meta-features and bagging. Input
    ``(n_epochs, n_channels, n_times)``; every step is fitted on the training data.
    """
    from neurocoach.eeg.erp_features import make_xdawn_tangent_space

    feats = make_xdawn_tangent_space(nfilter)
    return Pipeline(feats.steps + [("scale", StandardScaler()),
                                   ("logreg", LogisticRegression(C=C, max_iter=1000))])

