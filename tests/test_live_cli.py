"""The README's live commands, as processes: a virtual lab, a session killed mid-run and
resumed, then the replay of both recording parts to the same decisions (seed 001 killed
in its calibration, seed 000 in its online trials)."""

import json
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from neurocoach.bci.live.recording import load_recording


def _cli(*args):
    return [sys.executable, "-m", "neurocoach", *args]


def _stored_trials(run_dir, phase=None):
    db = run_dir / "run.sqlite"
    if not db.exists():
        return 0
    where, args = ("", ()) if phase is None else (" WHERE phase = ?", (phase,))
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=1.0) as con:
            return con.execute("SELECT COUNT(*) FROM live_trials" + where,
                               args).fetchone()[0]
    except sqlite3.OperationalError:  # the table is not there yet
        return 0


def _wait_for(predicate, timeout_s, what):
    stop = time.monotonic() + timeout_s
    while time.monotonic() < stop:
        if predicate():
            return
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _kill_and_resume(root, paradigm, calibration, online, speed, killed_when, what):
    """A virtual lab and a session of ``paradigm`` at ``speed``; the session is killed
    (SIGKILL) once ``killed_when(run_dir)`` holds, then resumed to its end. Returns
    ``(run_dir, trials stored at the kill, the resume's CompletedProcess, the lab's output)``."""
    run_dir = root / "run"
    lab_file = root / "lab.yaml"
    lab_file.write_text(f"paradigm: {paradigm}\ncalibration_trials: {calibration}\n")
    lab = subprocess.Popen(_cli("live", "virtual-lab", "--paradigm", paradigm, "--trials",
                                str(online), "--speed", str(speed)), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
    session = None
    try:
        session = subprocess.Popen(_cli("live", "run", "--paradigm", paradigm, "--trials",
                                        str(online), "--config", str(lab_file),
                                        "--out", str(run_dir)),
                                   stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        _wait_for(lambda: killed_when(run_dir), 120, what)
        session.send_signal(signal.SIGKILL)
        session.wait(timeout=10)
        killed_at = _stored_trials(run_dir)
        resumed = subprocess.run(_cli("live", "run", "--paradigm", paradigm, "--resume",
                                      str(run_dir)), capture_output=True, text=True,
                                 timeout=300)
        lab_out, _ = lab.communicate(timeout=60)
    finally:
        for proc in (session, lab):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()
    return run_dir, killed_at, resumed, lab_out


@pytest.fixture(scope="module")
def crashed_and_resumed(tmp_path_factory):
    """seed001 at 20 times real time, calibrated on the fewest trials a lab file allows
    (25, to keep the suite short): killed (SIGKILL) after 12 trials, then resumed."""
    return _kill_and_resume(tmp_path_factory.mktemp("cli"), "seed001", 25, 6, 20,
                            lambda run_dir: _stored_trials(run_dir) >= 12, "12 stored trials")


def test_a_killed_session_resumes_to_its_end_losing_no_trial(crashed_and_resumed):
    run_dir, killed_at, resumed, lab_out = crashed_and_resumed
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    assert "virtual lab: the session is complete" in lab_out
    result = json.loads((run_dir / "live.json").read_text())
    trials = [t["trial"] for t in result["trials"]]
    assert trials == list(range(len(trials))) and len(trials) > killed_at >= 12
    assert sum(t["phase"] == "online" for t in result["trials"]) == 6
    assert result["config"]["calibration_trials"] == 25  # the lab file's, kept on resume
    # two recording parts: the one the crash cut still loads
    assert result["recording_parts"] == ["recording.xdf", "recording-2.xdf"]
    for name in result["recording_parts"]:
        ids = {s["info"]["source_id"][0] for s in load_recording(run_dir / name)}
        assert "neurocoach-lab-eeg" in ids, ids


def test_resume_of_a_complete_session_is_refused_in_one_line(crashed_and_resumed):
    run_dir = crashed_and_resumed[0]
    again = subprocess.run(_cli("live", "run", "--paradigm", "seed001", "--resume",
                                str(run_dir)), capture_output=True, text=True, timeout=60)
    assert again.returncode == 2
    assert again.stderr.strip().count("\n") == 0 and "complete" in again.stderr


def test_the_replay_of_both_parts_decides_as_the_session_did(crashed_and_resumed, tmp_path):
    run_dir = crashed_and_resumed[0]
    out = tmp_path / "replay"
    replayed = subprocess.run(_cli("live", "replay", str(run_dir), "--out", str(out),
                                   "--speed", "20"), capture_output=True, text=True,
                              timeout=300)
    assert replayed.returncode == 0, replayed.stdout + replayed.stderr
    assert "every trial's decision equals the original's" in replayed.stdout, replayed.stdout
    assert "the replay's own latency" in replayed.stdout, replayed.stdout
    original = json.loads((run_dir / "live.json").read_text())
    replay = json.loads((out / "live.json").read_text())
    assert [(t["trial"], t["decision"]) for t in replay["trials"]] == [
        (t["trial"], t["decision"]) for t in original["trials"]]
    verdict = json.loads((out / "replay.json").read_text())
    assert verdict["same_decisions"] and verdict["differing_trials"] == []
    # the store commits each trial at once, the recorder in chunks: the trials just
    # before the kill may be in the store only; they are said, and few
    killed_at = crashed_and_resumed[1]
    assert all(t < killed_at for t in verdict["not_replayed"])
    assert len(verdict["not_replayed"]) <= killed_at // 2, verdict


def test_seed000_killed_in_its_online_trials_resumes_and_replays_the_same(tmp_path):
    """A SIGKILL in seed 000's online trials: the resume decides the rest with the
    automaton rebuilt from the store (every rewarded trial's update, before and after the
    kill, is in it), and the replay, as a new session then a resume, decides the same."""
    run_dir, killed_at, resumed, _ = _kill_and_resume(
        tmp_path, "seed000", 10, 6, 20, lambda run_dir: _stored_trials(run_dir, "online") >= 3,
        "3 online trials")
    assert resumed.returncode == 0, resumed.stdout + resumed.stderr
    original = json.loads((run_dir / "live.json").read_text())
    trials = [t["trial"] for t in original["trials"]]
    assert trials == list(range(len(trials))) and len(trials) > killed_at
    online = [t for t in original["trials"] if t["phase"] == "online"]
    after = [t for t in online if t["trial"] >= killed_at]  # decided by the resumed part
    assert len(online) == 6 and after and sum(t["decision"] is not None for t in after) >= 1
    rewarded = sum(t["reward"] is not None and not t["excluded"] for t in online)
    assert sum(original["learner"]["n_updates"]) == rewarded, (original["learner"], online)
    assert original["recording_parts"] == ["recording.xdf", "recording-2.xdf"]

    out = tmp_path / "replay"
    replayed = subprocess.run(_cli("live", "replay", str(run_dir), "--out", str(out),
                                   "--speed", "20"), capture_output=True, text=True,
                              timeout=300)
    assert replayed.returncode == 0, replayed.stdout + replayed.stderr
    replay = json.loads((out / "live.json").read_text())
    assert [(t["trial"], t["decision"]) for t in replay["trials"]] == [
        (t["trial"], t["decision"]) for t in original["trials"]]
    assert replay["learner"] == original["learner"]
    verdict = json.loads((out / "replay.json").read_text())
    assert verdict["same_decisions"] and verdict["differing_trials"] == []
    # the trials after the kill are replayed, not copied from the store
    assert all(t < killed_at for t in verdict["not_replayed"]), verdict
