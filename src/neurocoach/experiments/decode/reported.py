"""The seeds' published decoding numbers, transcribed; never ours, never used to tune.

Seed 000 Tables II (5-fold accuracies, %), III (SVM grid) and IV; seed 001 Tables
I-II (5-class confusion matrices, % of each true class) and the derived accuracies
of its section III.A. Fractions throughout.
"""

from __future__ import annotations

import numpy as np

# Table II: classifier -> (ERD/ERS WC, ERD/ERS AAR, ErrP WC, ErrP AAR)
_TABLE_II = {
    "lda": (78.98, 79.09, 78.55, 87.56),
    "qda": (86.99, 89.91, 89.77, 83.81),
    "ff_bpnn": (79.78, 81.68, 76.92, 73.14),
    "cf_bpnn": (81.20, 85.30, 87.88, 76.19),
    "naive_bayes": (85.66, 89.66, 77.81, 89.99),
    "svm": (96.15, 95.22, 89.99, 96.78),
}

# Table III: detector -> feature -> kernel -> rows over C (0.5, 1, 5), columns over
# sigma (0.01, 0.75, 1, 2) or degree (1, 2, 3, 4)
_TABLE_III = {
    "erd": {
        "aar": {"rbf": [[71.65, 83.56, 80.22, 77.65], [76.45, 95.22, 88.44, 86.44],
                        [66.55, 78.11, 73.33, 69.11]],
                "poly": [[73.65, 81.56, 70.21, 79.45], [71.41, 75.22, 78.44, 76.14],
                         [69.55, 71.12, 71.33, 93.11]]},
        "wc": {"rbf": [[78.95, 96.15, 85.12, 87.15], [86.45, 90.22, 88.44, 71.44],
                       [61.55, 68.11, 89.33, 80.11]],
               "poly": [[78.90, 86.98, 87.14, 76.98], [70.95, 93.57, 81.82, 79.65],
                        [91.56, 70.22, 88.44, 77.44]]},
    },
    "errp": {
        "aar": {"rbf": [[82.67, 90.18, 78.97, 87.99], [78.97, 67.88, 78.99, 87.65],
                        [67.57, 89.66, 56.86, 78.90]],
                "poly": [[87.65, 81.56, 70.89, 69.95], [76.89, 75.22, 96.78, 89.18],
                         [78.85, 87.19, 76.39, 67.88]]},
        "wc": {"rbf": [[45.87, 78.87, 68.98, 89.99], [67.98, 89.06, 78.99, 78.99],
                       [89.80, 78.95, 67.87, 87.66]],
               "poly": [[89.79, 87.98, 78.89, 78.98], [70.95, 87.67, 87.76, 79.65],
                        [89.15, 71.23, 88.44, 79.49]]},
    },
}

# Seed 001 Tables I (P1) and II (P2): rows true Left-2..Right-2, columns predicted
SEED001_CONFUSION = {
    "P1": [[74.17, 20.83, 3.33, 0.83, 0.83], [20.00, 68.33, 9.17, 2.50, 0.00],
           [2.50, 7.50, 79.17, 8.33, 2.50], [0.83, 6.67, 5.00, 68.33, 19.17],
           [1.67, 0.83, 5.83, 21.67, 70.00]],
    "P2": [[62.50, 25.83, 2.50, 2.50, 6.67], [23.33, 61.67, 10.00, 4.17, 0.83],
           [2.50, 5.00, 78.33, 5.83, 8.33], [1.67, 5.83, 7.50, 60.00, 25.00],
           [5.83, 8.33, 4.17, 23.33, 58.33]],
}


def derived_accuracies(confusion: list[list[float]] | np.ndarray) -> dict[str, float]:
    """Seed 001's derived accuracies from a 5x5 matrix (rows: true Left-2..Right-2).

    ``left_vs_right``: share of the error trials (rows Left-2, Left-1, Right-1,
    Right-2) predicted on the correct side (the two left or the two right columns);
    ``large``: mean of the Left-2 and Right-2 diagonal cells; ``small``: mean of the
    Left-1 and Right-1 diagonal cells (the paper's 72.08 / 68.33 % for P1 are exactly
    these means of its Table I). Rows are normalised first; fractions returned.
    """
    m = np.asarray(confusion, dtype=float)
    m = m / m.sum(axis=1, keepdims=True)
    side = np.mean([m[0, :2].sum(), m[1, :2].sum(), m[3, 3:].sum(), m[4, 3:].sum()])
    return {"left_vs_right": float(side), "large": float((m[0, 0] + m[4, 4]) / 2),
            "small": float((m[1, 1] + m[3, 3]) / 2), "correct": float(m[2, 2])}


def _frac(v):
    if isinstance(v, dict):
        return {k: _frac(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_frac(x) for x in v]
    return round(v / 100.0, 6)


SEED000_DECODING: dict = {
    "source": "seed 000, Tables II-IV (5-fold CV accuracy; Table IV sensitivity/specificity)",
    "table_ii": {clf: {"erd": {"wc": _frac(v[0]), "aar": _frac(v[1])},
                       "errp": {"wc": _frac(v[2]), "aar": _frac(v[3])}}
                 for clf, v in _TABLE_II.items()},
    "table_iii": _frac(_TABLE_III),
    "table_iii_axes": {"C": [0.5, 1, 5], "sigma": [0.01, 0.75, 1, 2], "degree": [1, 2, 3, 4]},
    "table_iv": {"errp": {"sensitivity": 0.89, "specificity": 0.97},
                 "erd": {"sensitivity": 0.96, "specificity": 0.85}},
}

SEED001_DECODING: dict = {
    "source": "seed 001, Tables I-II (10-fold CV, AdaBoost + functional trees, 5 classes) "
              "and section III.A",
    "confusion": {p: _frac(m) for p, m in SEED001_CONFUSION.items()},
    "derived": {p: derived_accuracies(m) for p, m in SEED001_CONFUSION.items()},
    "derived_text": {"left_vs_right": "over 90 %", "P1": {"large": 0.7208, "small": 0.6833},
                     "P2": {"large": 0.6042, "small": 0.6083}},
}
