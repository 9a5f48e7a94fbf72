"""The replay's watch: a played replay is stopped only once its session stands still.

A loaded machine reads a fast replay's samples, and fits its decoder, long after the
player sent them; the watch must wait for as long as the loop moves, and stop a session
that waits, with nothing to read, for a trial the recording does not hold.
"""

import threading
import time

import pytest

from neurocoach.experiments.live import replay


class _Session:
    """What the watch reads of a session: its progress, its events."""

    def __init__(self, steps, read_s=10.0):
        self.steps = list(steps)  # progress tuples, one per look, the last repeated
        self.finished = threading.Event()
        self.stop_event = threading.Event()
        self.looks = 0
        self.read_s = read_s  # the last EEG stamp read

    def last_read_stamp(self):
        return self.read_s

    def progress(self):
        self.looks += 1
        return self.steps[min(self.looks, len(self.steps)) - 1]


class _Player:
    def __init__(self, sent_s):
        self.done = threading.Event()
        self.done.set()
        self.sent_eeg_s = sent_s


@pytest.fixture(autouse=True)
def quick(monkeypatch):
    monkeypatch.setattr(replay, "_WATCH_S", 0.01)
    monkeypatch.setattr(replay, "_GRACE_S", 0.2)
    monkeypatch.setattr(replay, "_QUIET_S", 0.05)


def _watch(session, stop_after=None, sent_s=20.0, stuck=None):
    """How long the watch let ``session`` run after its part was played (s)."""
    started = time.monotonic()
    replay._stop_when_stuck(_Player(sent_s), session, stop_after,
                            {} if stuck is None else stuck)
    return time.monotonic() - started


def test_a_session_that_stands_still_is_stopped_after_the_grace():
    session, stuck = _Session([(100, 5, False)]), {}  # it read 10 s of the 20 s sent
    waited = _watch(session, stuck=stuck)
    assert session.stop_event.is_set() and stuck == {"read_all": False}
    assert 0.2 <= waited < 1.0


def test_one_that_read_every_sample_sent_is_stopped_sooner(monkeypatch):
    monkeypatch.setattr(replay, "_GRACE_S", 1.0)
    session, stuck = _Session([(100, 5, False)], read_s=20.0 - 0.05), {}  # within tolerance
    waited = _watch(session, stop_after=9, stuck=stuck)
    assert session.stop_event.is_set() and stuck == {"read_all": True}
    assert 0.05 <= waited < 1.0


def test_reading_and_deciding_keep_the_session_going_past_the_grace():
    # 60 looks (0.6 s, three graces) of samples read and trials committed, then still
    steps = [(100 + 10 * k, 5 + k // 10, False) for k in range(60)]
    session = _Session(steps)
    waited = _watch(session)
    assert session.stop_event.is_set() and session.looks > 60
    assert waited >= 0.6 + 0.2


def test_a_fit_under_way_is_never_standing_still():
    session = _Session([(100, 5, True)] * 60 + [(100, 5, False)])
    waited = _watch(session)
    assert session.stop_event.is_set() and waited >= 0.6 + 0.2


def test_a_session_that_ends_by_itself_is_not_stopped():
    session, stuck = _Session([(100 + k, 5, False) for k in range(1000)]), {}
    threading.Timer(0.3, session.finished.set).start()
    waited = _watch(session, stuck=stuck)
    assert not session.stop_event.is_set() and stuck == {}
    assert 0.3 <= waited < 1.0


@pytest.mark.parametrize("trials, said", [([7], "7"), ([3, 4, 5, 9], "3-5, 9"),
                                          ([176, 10, 11, 175], "10-11, 175-176")])
def test_trials_not_replayed_are_said_as_runs(trials, said):
    assert replay.trial_ranges(trials) == said
