"""Live sessions against a virtual lab in another process: faults, then their replay.

The lab (``tests/live_lab.py``) plays at 20 times real time under a stream prefix of
its own and injects the faults a lab sees: samples dropped or NaN, a marker nobody
knows, a release or a throw that never comes, a move the screen never shows or shows
wrong, the EEG stopping and catching up, an outlet destroyed and restarted with the same
source id, an impostor stream with the lab's name; in this process the decoder raises
once. Each fault must exclude the trials it touches, with its reason, and the session
must go on to its end; the replay of its recording must decide every trial alike.
"""

import time

import pytest

from live_helpers import run_live
from neurocoach.bci.feedback import FeedbackDecoder
from neurocoach.experiments.live.replay import replay_session
from neurocoach.experiments.live.seed000 import Seed000Live
from neurocoach.experiments.live.seed001 import Seed001Live
from neurocoach.experiments.live.session import LiveSession
from neurocoach.store import run_store

DECISION_KEYS = {"trial", "phase", "decision", "reward", "latency_ms", "excluded", "reason"}


def _raise_on_call(n, real, skip=lambda: False):
    """``real`` that raises on its n-th call but those ``skip()`` says to leave uncounted
    (a decoder bug in one trial)."""
    calls = {"n": 0}

    def decode(*args, **kwargs):
        if skip():
            return real(*args, **kwargs)
        calls["n"] += 1
        if calls["n"] == n:
            raise RuntimeError("decoder bug")
        return real(*args, **kwargs)

    return decode


class _FlakyDecoder:
    """Seed 001's fitted decoder, raising on its n-th prediction."""

    def __init__(self, decoder, n):
        self.decoder = decoder
        self.predict = _raise_on_call(n, decoder.predict)


def _with_decoder_bug(monkeypatch, paradigm):
    if paradigm == "seed000":
        # the bug is in the 4th decision's call: the warm-up's calls fall where the timing
        # puts them (one per trial at most, or none), so they are not counted
        warming = {"now": False}
        warm_up = Seed000Live._warm_up

        def flagged_warm_up(self, *args):
            warming["now"] = True
            try:
                warm_up(self, *args)
            finally:
                warming["now"] = False

        monkeypatch.setattr(Seed000Live, "_warm_up", flagged_warm_up)
        monkeypatch.setattr(FeedbackDecoder, "decode_windows",
                            _raise_on_call(4, FeedbackDecoder.decode_windows,
                                           skip=lambda: warming["now"]))
    else:
        start = Seed001Live._start_online
        monkeypatch.setattr(Seed001Live, "_start_online", lambda self, decoder, confusion:
                            start(self, _FlakyDecoder(decoder, 4), confusion))


#: The replay's machine is slow: its seed-001 fit takes this much longer (wall time). A
#: replay that gave its session a fixed 11 s after the recording was played stopped at
#: trial 165 of 177 with 8 s here; a CI run on a loaded machine failed so.
SLOW_FIT_S = 10.0


def _with_slow_fit(monkeypatch, delay_s):
    from neurocoach.experiments.live import seed001

    real = seed001.fit_in_thread

    def slow(work, done):
        def late():
            time.sleep(delay_s)
            return work()
        return real(late, done)

    monkeypatch.setattr(seed001, "fit_in_thread", slow)


#: ... and its seed-000 session connects this much later than its player's streams
#: appear (wall time; the player leads its first sample by 5 s).
SLOW_START_S = 8.0


def _with_slow_start(monkeypatch, delay_s):
    connect = LiveSession._connect

    def slow(self):
        time.sleep(delay_s)
        connect(self)

    monkeypatch.setattr(LiveSession, "_connect", slow)


DATA_FAULTS = {
    # served trial -> fault; calibration is served 0-21 (seed 000) or 0-29 (seed 001)
    "seed000": {2: "nan", 4: "gap", 6: "unknown", 8: "no_release", 10: "no_throw",
                26: "stall"},
    "seed001": {2: "nan", 6: "unknown", 9: "no_move", 12: "wrong_move", 36: "stall"},
}
REASONS = {
    "seed000": ["NaN or infinite samples inside the window", "gap in the EEG time stamps",
                "unknown marker 'banana'", "no release within 3 s of the go cue",
                "no throw sample from the tracker", "late: the decision would miss",
                "decoder error: RuntimeError"],
    "seed001": ["the filters were settling after a gap", "unknown marker 'banana'",
                "no move marker within 4 s", "the robot reached basket",
                "late: the decision would miss", "decoder error: RuntimeError"],
}


@pytest.fixture(scope="module", params=["seed000", "seed001"])
def faulty(request, tmp_path_factory):
    """A session through the data's faults, and its replay (the decoder bug in both)."""
    paradigm = request.param
    with pytest.MonkeyPatch.context() as mp:
        _with_decoder_bug(mp, paradigm)
        run = run_live(tmp_path_factory.mktemp(paradigm) / "run", paradigm,
                       faults=DATA_FAULTS[paradigm], impostor=True, online=12)
    with pytest.MonkeyPatch.context() as mp:
        _with_decoder_bug(mp, paradigm)
        if paradigm == "seed001":
            _with_slow_fit(mp, SLOW_FIT_S)
        else:
            _with_slow_start(mp, SLOW_START_S)
        out = run.run_dir.parent / "replay"
        out.mkdir()
        replay = replay_session(run.run_dir, out, speed=20.0)
    return paradigm, run, replay


@pytest.fixture(scope="module")
def dropped(tmp_path_factory):
    """A seed-001 session whose EEG and marker outlets are destroyed and restarted."""
    return run_live(tmp_path_factory.mktemp("drops") / "run", "seed001",
                    faults={20: "markers_drop", 28: "eeg_drop"}, online=10)


def test_each_fault_excludes_its_trial_with_its_reason(faulty):
    paradigm, run, _ = faulty
    excluded = [t["reason"] for t in run.result["trials"] if t["excluded"]]
    for reason in REASONS[paradigm]:
        assert any(reason in r for r in excluded), (reason, excluded)
    online = [t for t in run.result["trials"] if t["phase"] == "online"]
    assert len(online) == 12
    # faults touch few trials: the online ones decided are the rest
    decided = [t for t in online if not t["excluded"]]
    assert len(decided) >= 5, excluded
    for t in decided:
        assert t["deadline_met"] and t["latency_ms"] <= 1e3 * run.result["config"][
            "protocol"]["deadline_s"]


def test_faults_are_logged_with_what_the_loop_did(faulty):
    _, run, _ = faulty
    kinds = {f["kind"] for f in run.result["faults"]}
    for kind in ("unknown marker", "late", "decoder error", "eeg stalled", "eeg resumed"):
        assert kind in kinds, (kind, sorted(kinds))
    assert all(f["action"] and f["detail"] for f in run.result["faults"])
    with run_store.open_existing(run.run_dir) as store:
        stored = store.live_faults(int(store.run()["run_id"]))
    assert [f["kind"] for f in stored] == [f["kind"] for f in run.result["faults"]]


def test_a_restarted_outlet_is_found_again_within_2_s_and_its_gap_excluded(dropped):
    run = dropped
    kinds = [f["kind"] for f in run.result["faults"]]
    for role in ("eeg", "markers"):
        assert f"{role} lost" in kinds and f"{role} recovered" in kinds, kinds
        restarted = [e["local_time_s"] for e in run.report["injected"]
                     if e.get("restarted") == role]
        recovered = [f["local_time_s"] for f in run.result["faults"]
                     if f["kind"] == f"{role} recovered"]
        assert 0 < recovered[0] - restarted[0] < 2.0, recovered[0] - restarted[0]
    uids = {f["detail"] for f in run.result["faults"] if f["kind"] == "eeg recovered"}
    assert run.result["source"]["eeg"]["uid"] not in uids  # a new uid, the same source id
    online = [t for t in run.result["trials"] if t["phase"] == "online"]
    assert len(online) == 10
    # the drops come in calibration: the trials they touch are excluded, and only they
    excluded = [t["reason"] for t in run.result["trials"] if t["excluded"]]
    assert excluded and all(r.startswith(("the filters were settling", "no move marker",
                                          "the eeg stream was lost", "late"))
                            for r in excluded), excluded
    assert sum(not t["excluded"] for t in online) >= 3


def test_an_impostor_with_the_lab_s_name_is_never_read(faulty):
    _, run, _ = faulty
    assert run.result["source"]["eeg"]["source_id"] == run.result["config"]["streams"][
        "eeg"]["source_id"]
    assert "impostor" not in {s.get("source_id") for s in run.result["source"].values()
                              if isinstance(s, dict)}


def test_every_trial_is_published_and_a_late_one_without_its_decision(faulty):
    _, run, _ = faulty
    assert run.decisions[-1] == {"event": "complete"}
    published = [m for m in run.decisions if "trial" in m]
    assert all(set(m) == DECISION_KEYS for m in published)
    assert [m["trial"] for m in published] == [t["trial"] for t in run.result["trials"]]
    for m, t in zip(published, run.result["trials"], strict=True):
        assert (m["decision"], m["excluded"], m["reason"]) == (
            t["decision"], t["excluded"], t["reason"])
    late = [m for m in published if str(m["reason"]).startswith("late")]
    assert late and all(m["decision"] is None for m in late)


def test_the_run_store_holds_every_trial_and_the_recording_loads(faulty):
    from neurocoach.bci.live.recording import load_recording

    _, run, _ = faulty
    with run_store.open_existing(run.run_dir) as store:
        trials = store.live_trials(int(store.run()["run_id"]))
    assert [r["trial"] for r, _ in trials] == list(range(len(run.result["trials"])))
    streams = load_recording(run.run_dir / run.result["recording"])
    ids = {s["info"]["source_id"][0] for s in streams}
    assert set(run.result["source"]["outputs"].values()) <= ids
    assert run.result["config"]["streams"]["eeg"]["source_id"] in ids


def test_the_replay_decides_every_trial_as_the_session_did(faulty):
    _, run, replay = faulty
    verdict = {k: replay[k] for k in ("n_trials", "n_original", "differing_trials")}
    assert replay["same_decisions"] is True and not replay.get("stopped"), verdict
    mine = [(t["trial"], t["decision"]) for t in replay["trials"]]
    theirs = [(t["trial"], t["decision"]) for t in run.result["trials"]]
    assert mine == theirs


def test_the_replay_of_a_stopped_session_stops_at_its_last_trial(tmp_path):
    """A session the operator stopped never completed: its replay decides its trials as
    it did and stops at its trial count, not at a decision of its own past it."""
    run = run_live(tmp_path / "run", "seed001", calibration=25, online=6,
                   session_kwargs={"stop_after": 8})
    assert run.result == {"stopped": True, "trials": 8}
    out = tmp_path / "replay"
    out.mkdir()
    replay = replay_session(run.run_dir, out, speed=20.0)
    verdict = {k: replay[k] for k in ("n_trials", "n_original", "differing_trials",
                                      "not_replayed")}
    assert replay["stopped"] and replay["same_decisions"] is True, verdict
    assert verdict["n_trials"] == verdict["n_original"] == 8, verdict
