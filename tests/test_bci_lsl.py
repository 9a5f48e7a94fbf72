"""Trials over Lab Streaming Layer on loopback: what the player streams, the live
source assembles into the same recordings, and the detectors decide the same."""

from __future__ import annotations

import uuid

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.bci.feedback import FeedbackDecoder
from neurocoach.bci.lsl import LSLSessionPlayer, LSLTrialSource
from neurocoach.bci.source import SimulatedSession
from neurocoach.eeg import detectors as det
from neurocoach.eeg.simulate import DEFAULT_PARAMS, SEED000_CHANNELS, simulate_trials
from neurocoach.people.throwers import ExpertThrower
from neurocoach.world.ring_throw import draw_configurations

pytest.importorskip("mne_lsl")


@pytest.fixture(scope="module")
def trials():
    rng = np.random.default_rng(5)
    box = draw_configurations(rng.integers(36, size=6), rng)
    return list(SimulatedSession(ExpertThrower(), DEFAULT_PARAMS, box, rng).recordings())


@pytest.fixture(scope="module")
def decoder():
    rng = np.random.default_rng(6)
    errp = rng.random(160) < 0.5
    x = simulate_trials(np.ones(160, bool), errp, rng)
    erd, errp_det = det.make_detector_pair("ours")
    erd.fit(*det.erd_epochs(x))
    errp_det.fit(*det.errp_epochs(x, errp))
    return FeedbackDecoder(erd, errp_det)


def _name() -> str:
    return f"nc-test-{uuid.uuid4().hex[:8]}"


def test_streamed_trials_arrive_as_the_same_recordings(trials, decoder):
    name = _name()
    with LSLSessionPlayer(SEED000_CHANNELS, DEFAULT_PARAMS.sfreq_hz, name=name) as player:
        source = LSLTrialSource(name=name, timeout_s=5.0)
        try:
            assert player.wait_for_listener(5.0)
            assert player.play(trials) == len(trials)
            got = list(source.recordings(len(trials)))
        finally:
            source.close()
    assert source.channel_names == list(SEED000_CHANNELS)
    assert source.sfreq_hz == DEFAULT_PARAMS.sfreq_hz
    for sent, rec in zip(trials, got, strict=True):
        assert rec.eeg_v.shape == sent.eeg_v.shape
        np.testing.assert_allclose(rec.eeg_v, sent.eeg_v.astype(np.float32), rtol=0, atol=0)
        for field in ("fixation_s", "mpe_onset_s", "release_s", "flight_end_s", "decision_s"):
            assert getattr(rec.events, field) == pytest.approx(getattr(sent.events, field),
                                                               abs=1e-6)
        np.testing.assert_array_equal(rec.action_vector, sent.action_vector)
        np.testing.assert_array_equal(rec.throw.release_velocity_mps,
                                      sent.throw.release_velocity_mps)
        np.testing.assert_array_equal(rec.throw.q, sent.throw.q)
        assert rec.success is None and rec.miss_radial_m is None  # a live source cannot know
    # the decoders see what they would have seen offline (float32 on the wire)
    as_sent = [type(t)(t.eeg_v.astype(np.float32).astype(float), *list(t.__dict__.values())[1:])
               for t in trials]
    assert decoder.decode(got) == decoder.decode(as_sent)


def test_no_streams_is_a_clear_error():
    with pytest.raises(InputError, match="no LSL stream named .*-eeg"):
        LSLTrialSource(name=_name(), timeout_s=0.3)


def test_a_stalled_stream_times_out_with_what_it_got(trials):
    name = _name()
    with LSLSessionPlayer(SEED000_CHANNELS, DEFAULT_PARAMS.sfreq_hz, name=name) as player:
        source = LSLTrialSource(name=name, timeout_s=3.0)
        try:
            player.wait_for_listener(5.0)
            player.play(trials[:1])
            with pytest.raises(InputError, match="got 1 of 2"):
                list(source.recordings(2))
        finally:
            source.close()


def test_player_refuses_a_trial_with_other_channels(trials):
    with LSLSessionPlayer(SEED000_CHANNELS[:3], DEFAULT_PARAMS.sfreq_hz, name=_name()) as p:
        with pytest.raises(InputError, match="streams 3 channels"):
            p.play(trials[:1])
