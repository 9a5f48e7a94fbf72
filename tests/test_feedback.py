"""The hybrid BCI decision: no ERD/ERS -> unused; ErrP -> penalty; none -> reward."""

import numpy as np

from neurocoach.bci.feedback import PENALTY, REWARD, FeedbackDecoder


class Fixed:
    """A stand-in detector that answers with the trial's marker sample."""

    def __init__(self, channel):
        self.channel = channel

    def predict(self, X):
        return (X[:, self.channel, 0] > 0).astype(int)

    def decision_function(self, X):
        return X[:, self.channel, 0] * 3.0


def test_decision_table_of_seed_000():
    trials = np.zeros((3, 2, 4))
    trials[0, 0, 0], trials[0, 1, 0] = 1, -1  # throw seen, no ErrP
    trials[1, 0, 0], trials[1, 1, 0] = 1, 1  # throw seen, ErrP
    trials[2, 0, 0], trials[2, 1, 0] = -1, 1  # no ERD/ERS: ErrP not analysed
    decoder = FeedbackDecoder(Fixed(0), Fixed(1), lambda x: x, lambda x: x)
    ok, error, unused = decoder.decode(trials)
    assert (ok.erd_detected, ok.errp_detected, ok.reward) == (True, False, REWARD)
    assert ok.success is True
    assert (error.errp_detected, error.reward, error.success) == (True, PENALTY, False)
    assert error.errp_probability > 0.5 > ok.errp_probability
    assert (unused.erd_detected, unused.errp_detected, unused.reward) == (False, None, None)
    assert unused.success is None


def test_one_trial_decodes_as_it_does_in_a_batch():
    rng = np.random.default_rng(0)
    trials = rng.normal(size=(6, 2, 4))
    decoder = FeedbackDecoder(Fixed(0), Fixed(1), lambda x: x, lambda x: x)
    batch = decoder.decode(trials)
    assert [decoder.decode(t)[0] for t in trials] == batch
