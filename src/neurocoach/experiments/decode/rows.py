"""What the decoding benchmarks share: dataset sizes, result rows, CSV tables, checks.

One row per evaluated decoder (:func:`result_row`, :func:`cv_row`), written by every
paradigm of ``neurocoach decode benchmark`` (:mod:`~neurocoach.experiments.decode.benchmark`,
:mod:`~neurocoach.experiments.decode.errp`).
"""

from __future__ import annotations

import csv
import logging
from pathlib import Path

import numpy as np

from neurocoach._validate import InputError
from neurocoach.eeg.evaluation import cross_validate

__all__ = ["SIZES", "N_PERMUTATIONS", "result_row", "cv_row", "write_csv", "check_like_first"]

logger = logging.getLogger(__name__)

SIZES = {
    "seed000": {"small": {"n_subjects": 2, "n_sessions": 2, "trials_per_session": 60},
                "paper": {"n_subjects": 10, "n_sessions": 36, "trials_per_session": 50}},
    "seed001": {"small": {"n_subjects": 2, "n_sessions": 2, "runs_per_session": 2},
                "paper": {"n_subjects": 2, "n_sessions": 2, "runs_per_session": 6}},
}
"""Dataset sizes: ``paper`` is the seeds' scale (seed 000: 18,000 trials; seed 001:
two participants, 600 movements each, here split into two sessions)."""
#: Label permutations of the permutation test, by size.
N_PERMUTATIONS = {"small": 10, "paper": 50}

def result_row(detector: str, feature: str, classifier: str, res, **extra) -> dict:
    binary = res.auc is not None or res.sensitivity is not None
    return {"detector": detector, "feature": feature, "classifier": classifier,
            "accuracy": res.accuracy, "balanced_accuracy": res.balanced_accuracy,
            "auc": res.auc if binary else None,
            "sensitivity": res.sensitivity if binary else None,
            "specificity": res.specificity if binary else None,
            "ci95": list(res.ci95), "ci95_balanced_accuracy": list(res.ci95_balanced_accuracy),
            "ci95_auc": None if res.ci95_auc is None else list(res.ci95_auc),
            "cv": res.cv, "n_splits": res.n_splits, "n_epochs": res.n_epochs,
            "confusion_percent": res.confusion, **extra}


def cv_row(detector: str, feature: str, classifier: str, est, X, y, rng, **kw) -> dict:
    """Cross-validate and make a row; a decoder that cannot be fitted on these data
    (e.g. plain LDA with fewer trials than features: singular covariance) gives a row
    with ``error`` and no numbers, so nothing is dropped silently."""
    extra = {k: kw.pop(k) for k in ("source", "participant") if k in kw}
    try:
        res = cross_validate(est, X, y, rng=np.random.default_rng(rng.integers(2**31)), **kw)
    except np.linalg.LinAlgError as err:
        logger.warning("%s / %s / %s: %s", detector, feature, classifier, err)
        return {"detector": detector, "feature": feature, "classifier": classifier,
                "accuracy": None, "balanced_accuracy": None, "auc": None,
                "sensitivity": None, "specificity": None, "ci95": None,
                "cv": kw.get("cv", "stratified"), "error": str(err).splitlines()[0], **extra}
    return result_row(detector, feature, classifier, res, **extra)


def write_csv(path: Path, rows: list[dict], keys: list[str]) -> None:
    with open(path, "x", newline="") as handle:
        w = csv.DictWriter(handle, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})


def check_like_first(source: str, sfreq_hz: float, channels: list[str],
                     first_sfreq_hz: float, first_channels: list[str]) -> None:
    """Refuse a recording whose rate or channels differ from the dataset's first one."""
    if sfreq_hz != first_sfreq_hz:
        raise InputError(f"{source} is at {sfreq_hz:g} Hz, the first recording at "
                         f"{first_sfreq_hz:g} Hz; resample the recordings to one rate.")
    if channels != first_channels:
        raise InputError(f"{source} has channels {channels}; the first recording had "
                         f"{first_channels}: give recordings with one channel set.")
