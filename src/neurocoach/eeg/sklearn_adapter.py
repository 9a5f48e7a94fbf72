"""A 2-D adapter so that scikit-learn's estimator checks can test 3-D-epoch estimators.

:func:`sklearn.utils.estimator_checks.parametrize_with_checks` feeds 2-D arrays
``(n_samples, n_features)``. :class:`Epochs2D` reads each row as one epoch of
``n_channels`` channels (``n_features`` must be a multiple of it; the default 1 gives
one channel of ``n_features`` samples), hands ``(n, n_channels, n_times)`` to the
wrapped estimator, and flattens a 3-D output back to 2-D. It is a testing device,
not part of any pipeline.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.utils.validation import check_is_fitted, validate_data

__all__ = ["Epochs2D"]


class Epochs2D(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Wrap a transformer of epochs so that it takes and returns 2-D arrays.

    Parameters
    ----------
    estimator : transformer
        Takes ``(n, n_channels, n_times)``.
    n_channels : int
        Channels per row.

    Attributes
    ----------
    estimator_ : transformer
        The fitted clone.
    """

    def __init__(self, estimator=None, n_channels: int = 1) -> None:
        self.estimator = estimator
        self.n_channels = n_channels

    def _to3d(self, X: np.ndarray) -> np.ndarray:
        if X.shape[1] % self.n_channels:
            raise ValueError(f"{X.shape[1]} features are not a multiple of "
                             f"{self.n_channels} channels.")
        return X.reshape(X.shape[0], self.n_channels, -1)

    def fit(self, X, y=None) -> Epochs2D:
        """Fit a clone of the estimator on the reshaped rows; returns ``self``."""
        X = validate_data(self, X, dtype=np.float64)
        self.estimator_ = clone(self.estimator).fit(self._to3d(X), y)
        return self

    def transform(self, X) -> np.ndarray:
        """Transform and flatten back to 2-D."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False, dtype=np.float64)
        out = np.asarray(self.estimator_.transform(self._to3d(X)))
        return out.reshape(out.shape[0], -1)
