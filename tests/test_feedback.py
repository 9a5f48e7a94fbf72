"""The hybrid BCI decision: no ERD/ERS -> unused; ErrP -> penalty; none -> reward."""

import numpy as np

from neurocoach.bci.feedback import PENALTY, REWARD, FeedbackDecoder
from neurocoach.bci.protocol import TrialEvents
from neurocoach.bci.source import SimulatedSession, TrialRecording
from neurocoach.eeg.simulate import DEFAULT_PARAMS, phase_slices
from neurocoach.people.throw_parameters import ThrowParameters
from neurocoach.people.throwers import ExpertThrower
from neurocoach.world.ring_throw import draw_configurations

EVENTS = TrialEvents(0.0, 0.1, 0.2, 0.3, 0.4)  # at 10 Hz: windows [1, 2) and [0, 3)


class MarkerDetector:
    """A stand-in detector that answers with the first sample of channel ``channel``."""

    def __init__(self, channel):
        self.channel = channel

    def predict(self, X):
        return (X[:, self.channel, 0] > 0).astype(int)

    def decision_function(self, X):
        return X[:, self.channel, 0] * 3.0


def recording(erd_marker, errp_marker):
    eeg = np.zeros((2, 4))
    eeg[0, 1] = erd_marker  # first sample of the ERD/ERS window
    eeg[1, 0] = errp_marker  # first sample of the ErrP input
    params = ThrowParameters(np.zeros(5), np.zeros(5), np.zeros(3), np.zeros(3))
    return TrialRecording(eeg, 10.0, EVENTS, params, np.zeros(18), None, None)


def test_decision_table_of_seed_000():
    decoder = FeedbackDecoder(MarkerDetector(0), MarkerDetector(1))
    ok, error, unused = decoder.decode([recording(1, -1), recording(1, 1), recording(-1, 1)])
    assert (ok.erd_detected, ok.errp_detected, ok.reward, ok.success) == (True, False, REWARD, True)
    assert (error.errp_detected, error.reward, error.success) == (True, PENALTY, False)
    assert error.errp_probability > 0.5 > ok.errp_probability
    assert (unused.erd_detected, unused.errp_detected, unused.reward) == (False, None, None)
    assert unused.success is None


def test_windows_follow_the_trial_markers():
    events = TrialEvents.from_params(DEFAULT_PARAMS)
    slices = phase_slices(DEFAULT_PARAMS)
    assert events.erd_window(DEFAULT_PARAMS.sfreq_hz) == slices["mpe"]
    assert events.errp_input(DEFAULT_PARAMS.sfreq_hz) == slice(0, slices["flight"].stop)
    shifted = TrialEvents.from_params(DEFAULT_PARAMS, start_s=2.0)
    assert shifted.erd_window(200.0) == slice(600, 800)


def test_one_recording_decodes_as_it_does_in_a_batch():
    rng = np.random.default_rng(0)
    recordings = [recording(*rng.normal(size=2)) for _ in range(6)]
    decoder = FeedbackDecoder(MarkerDetector(0), MarkerDetector(1))
    assert [decoder.decode([r])[0] for r in recordings] == decoder.decode(recordings)


def test_simulated_session_yields_a_recording_per_throw_with_the_truth():
    rng = np.random.default_rng(1)
    box = draw_configurations(np.zeros(5, dtype=int), rng)
    recordings = list(SimulatedSession(ExpertThrower(), DEFAULT_PARAMS, box, rng).recordings())
    assert len(recordings) == 5
    for r in recordings:
        assert r.eeg_v.shape == (7, 690)
        assert r.action_vector.shape == (18,)
        assert isinstance(r.success, bool)


def test_the_errp_decision_is_the_fitted_detector_s_own_predict():
    """decode_windows takes the ErrP decision from the probability it computes (0.5):
    it must equal each fitted detector's predict, seed 000's SVM and our LDA."""
    from neurocoach.eeg import detectors as det
    from neurocoach.eeg.simulate import simulate_trials

    rng = np.random.default_rng(3)
    errp = rng.random(120) < 0.5
    trials = simulate_trials(np.ones(120, bool), errp, rng)
    X, y = det.errp_epochs(trials, errp)
    for detector in (det.make_errp_detector(), det.make_errp_detector_ours()):
        detector.fit(X[:80], y[:80])
        always = FeedbackDecoder(MarkerDetector(0), detector)
        erd_x = np.ones((40, 1, 1))  # the ERD/ERS stand-in finds a throw in every trial
        decided = [f.errp_detected for f in always.decode_windows(erd_x, X[80:])]
        assert decided == detector.predict(X[80:]).astype(bool).tolist()


def test_the_decision_step_by_step_equals_each_pipeline_s_own_calls():
    """decode_windows runs each fitted pipeline's steps itself (through_steps, the
    Pipeline's bookkeeping skipped): the ERD/ERS found and the ErrP probability must be
    the pipelines' own predict and predict_proba / decision_function, value for value,
    for both of seed 000's pairs, with and without scikit-learn's input checks."""
    from neurocoach.bci.feedback import through_steps
    from neurocoach.eeg import detectors as det
    from neurocoach.eeg.simulate import simulate_trials
    from neurocoach.experiments.live.common import fast_checks

    rng = np.random.default_rng(4)
    n = 160
    throws, errp = rng.random(n) < 0.5, rng.random(n) < 0.5
    trials = simulate_trials(throws, errp, rng)
    X_erd, y_erd = det.erd_epochs(trials)
    order = rng.permutation(len(y_erd))  # throws and rests, mixed
    X_erd, y_erd = X_erd[order], y_erd[order]
    X_errp, y_errp = det.errp_epochs(trials, errp)
    for pair in ("paper", "ours"):
        erd, errp_det = det.make_detector_pair(pair)
        erd.fit(X_erd[:120], y_erd[:120])
        errp_det.fit(X_errp[:100], y_errp[:100])
        decoder = FeedbackDecoder(erd, errp_det)
        held_erd, held_errp = X_erd[120:160], X_errp[100:140]
        for checks in (False, True):
            with fast_checks() if checks else np.errstate():
                got = decoder.decode_windows(held_erd, held_errp)
            assert [f.erd_detected for f in got] == erd.predict(held_erd).astype(bool).tolist()
            if hasattr(errp_det, "predict_proba") and pair == "ours":
                p = errp_det.predict_proba(held_errp)[:, 1]
            else:
                p = 1.0 / (1.0 + np.exp(-errp_det.decision_function(held_errp)))
            found = [f.errp_probability for f in got if f.erd_detected]
            np.testing.assert_array_equal(found, p[erd.predict(held_erd).astype(bool)])
    final, same = through_steps(MarkerDetector(0), held_erd)  # not a Pipeline: as it is
    assert isinstance(final, MarkerDetector) and same is held_erd
