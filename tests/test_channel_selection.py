"""The ANOVA channel choice (seed 001, section II.D) as a fold-fitted transformer,
checked against scipy's one-way ANOVA."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.stats

from neurocoach._validate import InputError
from neurocoach.eeg.channel_selection import SEED001_CANDIDATE_PAIRS, AnovaChannelSelector
from neurocoach.eeg.montages import SEED001_BIPOLAR_PAIRS, SEED001_CHANNELS


def _epochs(seed=0, n=160, n_ch=10, n_t=50, informative=(2, 6), shift=0.8):
    rng = np.random.default_rng(seed)
    y = np.arange(n) % 2
    X = rng.normal(size=(n, n_ch, n_t))
    for ch in informative:
        X[y == 1, ch, 20:40] += shift
    return X, y


def test_keeps_the_channels_that_carry_the_difference():
    X, y = _epochs()
    sel = AnovaChannelSelector(n_channels=2).fit(X, y)
    assert set(sel.selected_) == {2, 6}
    assert sel.transform(X).shape == (160, 2, 50)
    np.testing.assert_array_equal(sel.transform(X), X[:, sel.selected_])
    # outside the window that holds the difference the choice is noise
    late = AnovaChannelSelector(n_channels=2, start_sample=40).fit(X, y)
    assert late.scores_[[2, 6]].max() <= 3


def test_scores_count_what_scipy_calls_significant():
    X, y = _epochs(seed=1, shift=0.3)
    sel = AnovaChannelSelector(n_channels=3, start_sample=5, stop_sample=45).fit(X, y)
    _, p = scipy.stats.f_oneway(X[y == 0, :, 5:45], X[y == 1, :, 5:45], axis=0)
    np.testing.assert_array_equal(sel.scores_, (p < 0.05).sum(axis=1))


def test_candidates_hold_the_seeds_choice_over_its_electrodes():
    assert SEED001_CANDIDATE_PAIRS[:15] == SEED001_BIPOLAR_PAIRS
    assert len(set(SEED001_CANDIDATE_PAIRS)) == len(SEED001_CANDIDATE_PAIRS) == 33
    used = {c for pair in SEED001_CANDIDATE_PAIRS for c in pair}
    assert used <= set(SEED001_CHANNELS)
    assert not used & {"T7", "T8", "Fp1", "Fp2", "F7", "F8", "AF3", "AF4"}


def test_bad_input():
    X, y = _epochs()
    with pytest.raises(InputError, match="1 class"):
        AnovaChannelSelector().fit(X, np.zeros_like(y))
    with pytest.raises(InputError, match="n_channels"):
        AnovaChannelSelector(n_channels=11).fit(X, y)
    with pytest.raises(InputError, match="one label per epoch"):
        AnovaChannelSelector(n_channels=2).fit(X, y[:-1])
