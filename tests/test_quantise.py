"""Action quantisation: mixed-radix indices over equal-width bins."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.learn.quantise import ActionQuantiser


def test_eighteen_dimensions_with_two_bins_give_two_to_the_eighteen_actions():
    q = ActionQuantiser(np.zeros(18), np.ones(18))
    assert q.n_actions == 2**18
    assert q.index(np.full(18, 0.25))[0] == 0
    assert q.index(np.full(18, 0.75))[0] == 2**18 - 1
    first_only = np.full(18, 0.25)
    first_only[0] = 0.75
    assert q.index(first_only)[0] == 2**17  # first dimension most significant


def test_index_and_unravel_are_inverse_and_centres_fall_in_their_cells():
    rng = np.random.default_rng(0)
    q = ActionQuantiser(-np.ones(5), np.ones(5), bins_per_dim=3)
    x = rng.uniform(-1, 1, size=(200, 5))
    idx = q.index(x)
    np.testing.assert_array_equal(q.unravel(idx), q.bins(x))
    np.testing.assert_array_equal(q.index(q.centres(idx)), idx)


def test_values_outside_the_range_fall_into_the_end_bins():
    q = ActionQuantiser(np.zeros(2), np.ones(2))
    np.testing.assert_array_equal(q.bins([[-5.0, 7.0]]), [[0, 1]])


def test_from_samples_covers_the_observed_range():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(100, 4))
    q = ActionQuantiser.from_samples(x)
    np.testing.assert_allclose(q.low, x.min(axis=0))
    np.testing.assert_allclose(q.high, x.max(axis=0))
    assert ActionQuantiser.from_dict(q.to_dict()).index(x).tolist() == q.index(x).tolist()


def test_bad_ranges_are_refused_with_the_dimension_named():
    with pytest.raises(InputError, match="dimension 1"):
        ActionQuantiser(np.zeros(2), np.array([1.0, 0.0]))
    with pytest.raises(InputError, match="bins_per_dim must lie in"):
        ActionQuantiser(np.zeros(2), np.ones(2), bins_per_dim=0)
