"""Leak-free evaluation of decoders: cross-validation, metrics with 95 % intervals,
label-permutation tests.

:func:`cross_validate` refits a clone of the *whole* estimator (ICA, xDAWN, scalers,
ANOVA channel choice, classifier: whatever it holds) on each training fold and
predicts the held-out fold only. Splitters (:func:`make_cv`):

* ``'stratified'``: stratified k-fold, shuffled (5 folds for seed 000, 10 for 001);
* ``'session'`` / ``'subject'``: leave one group out, ``groups`` naming each
  epoch's session or subject.

Metrics: ``accuracy`` (mean over folds, as the seeds average their folds),
``balanced_accuracy``, ROC ``auc`` (binary, from ``decision_function`` or
``predict_proba``), ``sensitivity`` (recall of the positive class) and
``specificity`` (recall of the negative class), all from the pooled out-of-fold
predictions; ``confusion`` in percent of each true class (rows sum to 100).
Intervals: Wilson score interval for the pooled accuracy, sensitivity and
specificity; a stratified percentile bootstrap (1000 resamples of the out-of-fold
predictions) for balanced accuracy and AUC.

:func:`permutation_test` repeats the cross-validation with shuffled labels and
reports the chance distribution and the p-value ``(1 + #{perm >= score}) / (1 + n)``.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import scipy.stats
from sklearn.base import clone
from sklearn.metrics import balanced_accuracy_score, confusion_matrix, roc_auc_score
from sklearn.model_selection import LeaveOneGroupOut, StratifiedKFold

from neurocoach._validate import InputError, check_int, check_option

__all__ = ["CV_KINDS", "CVResult", "make_cv", "cross_validate", "permutation_test",
           "wilson_interval"]

logger = logging.getLogger(__name__)

CV_KINDS: tuple[str, ...] = ("stratified", "session", "subject")
"""Cross-validation schemes."""
_Z95 = 1.959963984540054


def wilson_interval(k: int, n: int, z: float = _Z95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n`` (95 % by default).

    The interval lies within [0, 1] and holds ``k / n``: its ends are exactly 0 and 1
    at ``k = 0`` and ``k = n`` (where the formula gives them up to rounding); with
    ``n = 0`` there is nothing to estimate and both ends are NaN (None in a results file).
    """
    if n <= 0:
        return float("nan"), float("nan")
    p = k / n
    den = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / den
    half = z * np.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / den
    lo = 0.0 if k <= 0 else max(0.0, float(centre - half))
    hi = 1.0 if k >= n else min(1.0, float(centre + half))
    return lo, hi


@dataclass
class CVResult:
    """Out-of-fold results of :func:`cross_validate` (fractions, not percent, except
    ``confusion``)."""

    cv: str
    n_splits: int
    classes: list
    accuracy: float
    fold_accuracy: list[float]
    balanced_accuracy: float
    auc: float | None
    sensitivity: float | None
    specificity: float | None
    ci95: tuple[float, float]
    ci95_balanced_accuracy: tuple[float, float]
    ci95_auc: tuple[float, float] | None
    ci95_sensitivity: tuple[float, float] | None
    ci95_specificity: tuple[float, float] | None
    confusion: list[list[float]]
    n_epochs: int
    y_true: np.ndarray = field(repr=False)
    y_pred: np.ndarray = field(repr=False)
    y_score: np.ndarray | None = field(default=None, repr=False)

    def row(self) -> dict:
        """The JSON-ready summary (no per-epoch arrays)."""
        return {
            "cv": self.cv, "n_splits": self.n_splits, "n_epochs": self.n_epochs,
            "accuracy": self.accuracy, "fold_accuracy": self.fold_accuracy,
            "balanced_accuracy": self.balanced_accuracy, "auc": self.auc,
            "sensitivity": self.sensitivity, "specificity": self.specificity,
            "ci95": list(self.ci95), "ci95_balanced_accuracy": list(self.ci95_balanced_accuracy),
            "ci95_auc": None if self.ci95_auc is None else list(self.ci95_auc),
            "ci95_sensitivity": None if self.ci95_sensitivity is None
            else list(self.ci95_sensitivity),
            "ci95_specificity": None if self.ci95_specificity is None
            else list(self.ci95_specificity),
            "confusion_percent": self.confusion,
            "classes": [str(c) for c in self.classes],
        }


def make_cv(kind: str, n_splits: int, y: np.ndarray, groups: np.ndarray | None,
            seed: int):
    """The splitter for ``kind``, after checking that it can split ``y``."""
    check_option("cv", kind, CV_KINDS)
    y = np.asarray(y)
    classes, counts = np.unique(y, return_counts=True)
    if classes.size < 2:
        raise InputError(f"labels hold one class only ({classes.tolist()}); a decoder "
                         "needs trials of at least two classes.")
    if kind == "stratified":
        n_splits = check_int("n_splits", n_splits, min_value=2)
        if counts.min() < n_splits:
            worst = classes[int(np.argmin(counts))]
            raise InputError(
                f"class {worst!r} has {counts.min()} trials, fewer than the {n_splits} "
                "folds; record more trials or use fewer folds.")
        return StratifiedKFold(n_splits=n_splits, shuffle=True, random_state=seed)
    if groups is None:
        raise InputError(f"cv={kind!r} needs the {kind} of every epoch (groups).")
    groups = np.asarray(groups)
    if groups.shape != y.shape:
        raise InputError(f"groups must have one entry per epoch ({y.size}); got {groups.shape}.")
    if np.unique(groups).size < 2:
        raise InputError(f"leave-one-{kind}-out needs at least two {kind}s; got one.")
    return LeaveOneGroupOut()


def _scores(model, X) -> np.ndarray | None:
    if hasattr(model, "decision_function"):
        try:
            s = np.asarray(model.decision_function(X), dtype=float)
            return s if s.ndim == 1 else None
        except (AttributeError, NotImplementedError):
            pass
    if hasattr(model, "predict_proba"):
        return np.asarray(model.predict_proba(X), dtype=float)[:, 1]
    return None


def _bootstrap(y: np.ndarray, y_pred: np.ndarray, y_score: np.ndarray | None,
               rng: np.random.Generator, n_boot: int = 1000, positive=1):
    """Stratified percentile bootstrap of balanced accuracy and AUC (vectorised)."""
    classes = np.unique(y)
    idx = np.concatenate([
        np.flatnonzero(y == c)[rng.integers(0, np.sum(y == c), size=(n_boot, np.sum(y == c)))]
        for c in classes], axis=1)  # (n_boot, n)
    yt, yp = y[idx], y_pred[idx]
    recalls = [np.sum((yt == c) & (yp == c), axis=1) / np.sum(yt == c, axis=1)
               for c in classes]
    bal = np.mean(recalls, axis=0)

    def ci(v: np.ndarray) -> tuple[float, float]:
        return float(np.percentile(v, 2.5)), float(np.percentile(v, 97.5))

    if y_score is None:
        return ci(bal), None
    pos = yt == positive
    ranks = scipy.stats.rankdata(y_score[idx], axis=1)
    n_pos = pos.sum(axis=1)
    n_neg = pos.shape[1] - n_pos
    auc = (np.sum(ranks * pos, axis=1) - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg)
    return ci(bal), ci(auc)


def cross_validate(estimator, X: np.ndarray, y: np.ndarray, *, cv: str = "stratified",
                   n_splits: int = 5, groups: np.ndarray | None = None,
                   rng: np.random.Generator, positive=1, bootstrap: bool = True
                   ) -> CVResult:
    """Cross-validate ``estimator`` on ``(X, y)``; nothing is fitted on a test fold.

    Parameters
    ----------
    estimator : sklearn estimator
        Cloned and refitted on every training fold.
    X : ndarray, shape (n_epochs, ...)
        Epochs ``(n, ch, t)`` or features ``(n, f)``.
    y : ndarray, shape (n_epochs,)
        Labels.
    cv : {'stratified', 'session', 'subject'}
        Splitting scheme; the last two need ``groups``.
    n_splits : int
        Folds of the stratified scheme.
    groups : ndarray, shape (n_epochs,), optional
        Session or subject of every epoch.
    rng : numpy.random.Generator
        Seeds the fold shuffle and the bootstrap.
    positive : label
        The positive class of a binary problem (sensitivity, AUC).
    bootstrap : bool
        Compute the bootstrap intervals.

    Returns
    -------
    CVResult
    """
    if not isinstance(rng, np.random.Generator):
        raise InputError("rng must be a numpy.random.Generator.")
    X = np.asarray(X)
    y = np.asarray(y)
    if y.shape != (X.shape[0],):
        raise InputError(f"y must have one label per epoch ({X.shape[0]}); got {y.shape}.")
    if not np.isfinite(X).all():
        bad = int(np.flatnonzero(~np.isfinite(X.reshape(X.shape[0], -1)).all(axis=1))[0])
        raise InputError(f"epoch {bad} holds NaN or infinite values; reject or repair it.")
    splitter = make_cv(cv, n_splits, y, groups, int(rng.integers(0, 2**31 - 1)))
    classes = np.unique(y)
    binary = classes.size == 2
    y_pred = np.empty_like(y)
    y_score = np.full(y.size, np.nan) if binary else None
    have_scores = binary
    fold_acc = []
    for train, test in splitter.split(np.zeros(y.size), y, groups):
        if np.unique(y[train]).size < 2:
            raise InputError(f"a training fold of {cv} CV holds one class only; "
                             "each group needs trials of every class.")
        model = clone(estimator).fit(X[train], y[train])
        y_pred[test] = model.predict(X[test])
        if have_scores:
            s = _scores(model, X[test])
            if s is None:
                have_scores = False
            else:  # decision_function and proba[:, 1] point to the last class
                last = list(getattr(model, "classes_", classes))[-1]
                y_score[test] = s if last == positive else -s
        fold_acc.append(float(np.mean(y_pred[test] == y[test])))
    n = y.size
    correct = int(np.sum(y_pred == y))
    cm = confusion_matrix(y, y_pred, labels=classes).astype(float)
    cm_pct = (100.0 * cm / cm.sum(axis=1, keepdims=True)).tolist()
    bal = float(balanced_accuracy_score(y, y_pred))
    sens = spec = auc = None
    ci_sens = ci_spec = None
    if binary:
        if positive not in classes:
            raise InputError(f"positive class {positive!r} is not among {classes.tolist()}.")
        pos, neg = y == positive, y != positive
        tp, tn = int(np.sum(y_pred[pos] == positive)), int(np.sum(y_pred[neg] != positive))
        sens, spec = tp / pos.sum(), tn / neg.sum()
        ci_sens, ci_spec = wilson_interval(tp, int(pos.sum())), wilson_interval(tn, int(neg.sum()))
        if have_scores:
            auc = float(roc_auc_score(pos, y_score))
        else:
            y_score = None
    ci_bal, ci_auc = ((float("nan"), float("nan")), None)
    if bootstrap:
        ci_bal, ci_auc = _bootstrap(y, y_pred, y_score if binary else None, rng,
                                    positive=positive)
    result = CVResult(
        cv=cv, n_splits=len(fold_acc), classes=classes.tolist(),
        accuracy=float(np.mean(fold_acc)), fold_accuracy=fold_acc, balanced_accuracy=bal,
        auc=auc, sensitivity=sens, specificity=spec, ci95=wilson_interval(correct, n),
        ci95_balanced_accuracy=ci_bal, ci95_auc=ci_auc, ci95_sensitivity=ci_sens,
        ci95_specificity=ci_spec, confusion=cm_pct, n_epochs=int(n), y_true=y,
        y_pred=y_pred, y_score=y_score)
    logger.info("%s CV (%d folds): accuracy %.3f, balanced %.3f", cv, len(fold_acc),
                result.accuracy, bal)
    return result


def permutation_test(estimator, X: np.ndarray, y: np.ndarray, *, n_permutations: int = 20,
                     cv: str = "stratified", n_splits: int = 5,
                     groups: np.ndarray | None = None, rng: np.random.Generator) -> dict:
    """Cross-validated accuracy against the accuracies of label-shuffled data.

    Labels are shuffled within groups when ``groups`` is given (so a session keeps its
    class balance). Returns ``score``, ``permutation_scores``, ``chance`` (their
    mean), ``p_value``.
    """
    n_permutations = check_int("n_permutations", n_permutations, min_value=1)
    y = np.asarray(y)
    seed = int(rng.integers(0, 2**31 - 1))
    score = cross_validate(estimator, X, y, cv=cv, n_splits=n_splits, groups=groups,
                           rng=np.random.default_rng(seed), bootstrap=False).accuracy
    perm = []
    for _ in range(n_permutations):
        if groups is None:
            y_perm = rng.permutation(y)
        else:
            y_perm = y.copy()
            for g in np.unique(groups):
                m = np.flatnonzero(np.asarray(groups) == g)
                y_perm[m] = rng.permutation(y[m])
        perm.append(cross_validate(estimator, X, y_perm, cv=cv, n_splits=n_splits,
                                   groups=groups, rng=np.random.default_rng(seed),
                                   bootstrap=False).accuracy)
    perm = np.asarray(perm)
    return {"score": float(score), "permutation_scores": perm.tolist(),
            "chance": float(perm.mean()),
            "p_value": float((1 + np.sum(perm >= score)) / (1 + n_permutations))}
