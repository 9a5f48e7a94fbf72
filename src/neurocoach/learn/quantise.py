"""Quantise continuous action vectors into the automaton's action indices.

Seed 000 counts its actions as the 3-D positions and 3-D velocities of three arm
junctions (shoulder, elbow, wrist) at release, each of the 18 components cut into 2
non-overlapping intervals whose union covers the component's feasible range: 2**18
actions (section I). Its abstract instead speaks of the ball's 3-D speed, which with the
three junction positions would give 2**12; we follow the 2**18 count of the body text.

The index of a vector is the mixed-radix number of its bins, the first dimension most
significant: ``index = sum_d bin_d * prod_{e > d} n_bins_e``.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import InputError, check_int


class ActionQuantiser:
    """Equal-width bins over a feasible range, per action dimension.

    Parameters
    ----------
    low, high : array-like of shape (n_dims,)
        The feasible range of each dimension. Values outside it fall into the end bins.
    bins_per_dim : int, default 2
        Intervals per dimension (seed 000: 2).

    Attributes
    ----------
    n_actions : int
        ``bins_per_dim ** n_dims``.
    edges : ndarray of shape (n_dims, bins_per_dim + 1)
        Bin edges per dimension.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, bins_per_dim: int = 2) -> None:
        self.low = np.asarray(low, dtype=float)
        self.high = np.asarray(high, dtype=float)
        self.bins_per_dim = check_int("bins_per_dim", bins_per_dim, min_value=1, max_value=16)
        if self.low.ndim != 1 or self.low.shape != self.high.shape:
            raise InputError(
                f"low and high must be 1-D of equal length; got shapes {self.low.shape} "
                f"and {self.high.shape}."
            )
        if np.any(~(self.high > self.low)):
            bad = int(np.argmax(~(self.high > self.low)))
            raise InputError(
                f"high must exceed low in every dimension; dimension {bad} has "
                f"low={self.low[bad]:g}, high={self.high[bad]:g}."
            )
        self.n_dims = len(self.low)
        self.n_actions = self.bins_per_dim**self.n_dims
        self.edges = np.linspace(self.low, self.high, self.bins_per_dim + 1, axis=1)
        self._radix = self.bins_per_dim ** np.arange(self.n_dims - 1, -1, -1)

    @classmethod
    def from_samples(cls, samples: np.ndarray, bins_per_dim: int = 2) -> ActionQuantiser:
        """Take the feasible range as the range spanned by ``samples`` (n, n_dims)."""
        samples = np.asarray(samples, dtype=float)
        if samples.ndim != 2 or len(samples) < 2:
            raise InputError(
                f"samples must have shape (n >= 2, n_dims); got {samples.shape}."
            )
        low, high = samples.min(axis=0), samples.max(axis=0)
        flat = high <= low
        high = np.where(flat, low + 1e-9, high)
        return cls(low, high, bins_per_dim)

    def bins(self, vectors: np.ndarray) -> np.ndarray:
        """Return the bin of each component, int array of shape (n, n_dims)."""
        vectors = np.atleast_2d(np.asarray(vectors, dtype=float))
        scaled = (vectors - self.low) / (self.high - self.low) * self.bins_per_dim
        return np.clip(np.floor(scaled), 0, self.bins_per_dim - 1).astype(np.int64)

    def index(self, vectors: np.ndarray) -> np.ndarray:
        """Return the action index of each vector, int array of shape (n,)."""
        return self.bins(vectors) @ self._radix

    def unravel(self, index: np.ndarray) -> np.ndarray:
        """Return the bins of each action index, shape (n, n_dims)."""
        index = np.atleast_1d(np.asarray(index, dtype=np.int64))
        return (index[:, None] // self._radix) % self.bins_per_dim

    def centres(self, index: np.ndarray) -> np.ndarray:
        """Return the centre of each action's cell, shape (n, n_dims)."""
        b = self.unravel(index)
        width = (self.high - self.low) / self.bins_per_dim
        return self.low + (b + 0.5) * width

    def to_dict(self) -> dict[str, list[float] | int]:
        return {"low": self.low.tolist(), "high": self.high.tolist(),
                "bins_per_dim": self.bins_per_dim}

    @classmethod
    def from_dict(cls, data: dict) -> ActionQuantiser:
        return cls(np.array(data["low"]), np.array(data["high"]), int(data["bins_per_dim"]))
