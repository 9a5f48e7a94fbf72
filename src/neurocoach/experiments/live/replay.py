"""``neurocoach live replay DIR``: a session's recording played back through the same loop.

The lab's streams of every recording part (``recording.xdf``, then ``recording-2.xdf``...
after a resume) are read with pyxdf and published again as live LSL streams, with their
own time stamps shifted to now and their original pacing (``speed`` times faster);
their source ids get ``-replay`` appended and so do the session's outputs, so a replay
never mixes with a lab's live streams. A :class:`~neurocoach.experiments.live.session.LiveSession`
with the original's config and seed runs on them in a new run directory: the first part
as a new session, each later part as a resume of it, exactly as the original went. Its
``live.json`` must hold the same decision for every trial (this is how a lab debugs a
session, and how the tests check the loop). The replay decides on the same data with
the same learner; only the deadline is the original's: a trial the original excluded as
late is excluded again, and no other, whatever the replaying machine's speed.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach._validate import InputError, check_float
from neurocoach.bci.live.config import LabConfig
from neurocoach.bci.live.recording import load_recording
from neurocoach.experiments.live.common import StreamClock, timing_description
from neurocoach.experiments.live.session import (
    RESULTS_FILENAME,
    LiveSession,
    import_before_the_loop,
)
from neurocoach.store import run_dir as rd
from neurocoach.store import run_store

__all__ = ["REPLAY_FILENAME", "REPLAY_SUFFIX", "RecordingPlayer", "check_replayable",
           "replay_session", "trial_ranges"]

logger = logging.getLogger(__name__)

#: Appended to the source ids and output names of a replay.
REPLAY_SUFFIX = "-replay"
#: The replay's verdict, beside its ``live.json``: ``replay_of``, ``same_decisions``,
#: ``n_trials``, ``n_original``, ``differing_trials``, ``not_replayed``.
REPLAY_FILENAME = "replay.json"
_TAIL_S = 2.0  # stream time played after the last recorded sample (rest, no trial)
_LEAD_S = 5.0  # the replay's first sample goes out this long after its streams appear
_GRACE_S = 10.0  # wall time a played replay may stand still before it is stopped
_QUIET_S = 3.0  # ... once its loop has read every sample sent
_WATCH_S = 0.1  # how often the watch looks at the replay's progress
#: Stream time the player sends at once, and may have sent beyond what the session has
#: read before it sends more. Small: a session that pulls what has piled up sees the
#: streams' samples interleaved otherwise than the original did (seed 000 then pairs a
#: calibration trial with another fixation: found with the session's start delayed by
#: 8 s, when the player, 20 s at a time, paid off the wall time it owed in a burst).
_AHEAD_S = 0.25
_IDLE_S = 0.0002  # the player's wait for the session to read on
_READ_TOLERANCE_S = 0.1  # a read stamp this close to the last sent is all of it (clocksync)
#: Exclusions that depend on the machine's timing or on how the streams' chunks
#: interleaved, not on the data: a replay takes them from the original.
_TIMING_REASONS = ("late", "no release within", "no move marker within", "unknown marker",
                   "no outcome marker", "no throw sample")


def _stream_by_source(streams: list[dict]) -> dict[str, dict]:
    out = {}
    for s in streams:
        info = s["info"]
        source = (info.get("source_id") or [""])[0]
        out[source] = s
    return out


class RecordingPlayer:
    """Publish one recording part's input streams again, with their recorded timing.

    Parameters
    ----------
    path : Path
        The XDF file.
    config : LabConfig
        The original session's (it names the input streams by source id).
    speed : float
        Times faster than the original session played.
    """

    def __init__(self, path: Path, config: LabConfig, speed: float = 1.0,
                 first_stamp: float | None = None) -> None:
        eeg_id = config.streams["eeg"].source_id
        # the session reads every input's stamps on the EEG's declared clock
        streams = _stream_by_source(load_recording(
            path, {spec.source_id: eeg_id for spec in config.streams.values()}))
        self.parts: dict[str, dict] = {}
        for role, spec in config.streams.items():
            if spec.source_id not in streams:
                raise InputError(f"{path}: no recorded stream with source_id "
                                 f"{spec.source_id!r} ({role}); it cannot be replayed.")
            self.parts[role] = streams[spec.source_id]
        self.speed = StreamClock.from_recorded(self.parts["eeg"]).speed * check_float(
            "speed", speed, min_value=0.01, max_value=10_000.0)
        self.config = config
        self.done = threading.Event()
        #: The stamp of the last EEG sample sent, on the replay's stream clock (None: none).
        self.sent_eeg_s: float | None = None
        #: What :meth:`play` raised, if it did (``replay_session`` raises it again).
        self.error: Exception | None = None
        starts = [float(s["time_stamps"][0]) for s in self.parts.values()
                  if len(s["time_stamps"])]
        self.first = min(starts)
        self.last = max(float(s["time_stamps"][-1]) for s in self.parts.values()
                        if len(s["time_stamps"]))
        self.stamps, self.values = {}, {}
        for role, s in self.parts.items():
            stamps = np.asarray(s["time_stamps"], float)
            # what the original session read: from its first EEG sample on
            half = 0.5 / float(self.parts["eeg"]["info"]["nominal_srate"][0])
            keep = stamps >= first_stamp - half if first_stamp is not None else \
                np.ones(stamps.size, bool)
            self.stamps[role] = stamps[keep]
            if s["info"]["channel_format"][0] == "string":
                self.values[role] = [v for v, k in zip(s["time_series"], keep, strict=True) if k]
            else:
                self.values[role] = np.asarray(s["time_series"], float)[keep]
        if first_stamp is not None:
            self.first = max(self.first, float(first_stamp))

    def replay_config(self) -> LabConfig:
        """The config of the replay session: the same, on the ``-replay`` source ids."""
        streams = {role: dataclasses.replace(spec, source_id=spec.source_id + REPLAY_SUFFIX,
                                             name=spec.name + REPLAY_SUFFIX, host=None)
                   for role, spec in self.config.streams.items()}
        return dataclasses.replace(self.config, streams=streams)

    def open(self) -> None:
        """Create the outlets (before the session connects)."""
        from mne_lsl.lsl import StreamInfo, StreamOutlet, local_clock

        origin = local_clock() + _LEAD_S  # the session connects before the first sample
        self.clock = StreamClock(self.speed, origin, origin)
        self._outlets = {}
        for role, stream in self.parts.items():
            spec = self.config.streams[role]
            info = stream["info"]
            n_channels = int(info["channel_count"][0])
            fmt = {"double64": "float64"}.get(info["channel_format"][0],
                                               info["channel_format"][0])
            sfreq = float(info["nominal_srate"][0])
            out = StreamInfo(spec.name + REPLAY_SUFFIX, spec.type, n_channels, sfreq, fmt,
                             spec.source_id + REPLAY_SUFFIX)
            if role == "eeg":
                try:
                    names = [c["label"][0] for c in
                             info["desc"][0]["channels"][0]["channel"]]
                    out.set_channel_names(names)
                except (KeyError, IndexError, TypeError):
                    pass
            timing_description(out, self.clock)  # every stream: its stamps' clock
            self._outlets[role] = StreamOutlet(out)

    def play(self, session: LiveSession | None = None) -> None:
        """Push every recorded sample at its time (blocking); sets :attr:`done` at the end.

        Parameters
        ----------
        session : LiveSession, optional
            The replay's. Nothing goes out before its loop reads (an inlet drops what came
            before it connected, the session what came before its loop); the player then
            sends at most :data:`_AHEAD_S` of stream time at once, and only once the loop
            has read all but the last :data:`_AHEAD_S` of the EEG sent (so at most twice
            that is unread), however slow the machine (an inlet holds 120 s: at 20 times
            the original's 20, 0.3 s of wall time). It stops early if the session ends.
        """
        from mne_lsl.lsl import local_clock

        try:
            if session is None or self._wait_for_reading(session):
                self._play(session, local_clock)
        except Exception as err:  # noqa: BLE001 (raised again by replay_session)
            self.error = err
        finally:
            self.done.set()

    def _wait_for_reading(self, session: LiveSession) -> bool:
        while not session.reading.wait(_WATCH_S):
            if session.finished.is_set():
                return False
        return True

    def _keep_behind(self, session: LiveSession | None) -> bool:
        """Wait for ``session`` to read all but the last :data:`_AHEAD_S` of the EEG sent.

        It reads on, so this ends; False if the session ended meanwhile.
        """
        if session is None:
            return True
        while not session.finished.is_set():
            read = session.last_read_stamp()
            read_s = self.clock.origin_stream_s if read is None else read
            if self.sent_eeg_s - read_s <= _AHEAD_S:
                return True
            time.sleep(_IDLE_S)
        return False

    def _play(self, session: LiveSession | None, local_clock: Callable[[], float]) -> None:
        events = sorted((float(stamp), role, i) for role, stamps in self.stamps.items()
                        for i, stamp in enumerate(stamps))
        shift = self.clock.origin_stream_s - self.first
        # the EEG sent so far, on the replay's stream clock
        self.sent_eeg_s = self.clock.origin_stream_s

        def wait_until(stamp: float) -> None:  # a recorded stamp's local time
            target = self.clock.to_local(stamp + shift)
            time.sleep(max(0.0, target - local_clock()))

        k = 0
        while k < len(events):
            wait_until(events[k][0])
            if not self._keep_behind(session):
                return
            # what is due, but no more than _AHEAD_S at once (a player that waited owes
            # a lot)
            due = min(self.clock.to_stream(local_clock()) - shift, events[k][0] + _AHEAD_S)
            batch: dict[str, list[int]] = {}
            while k < len(events) and events[k][0] <= due:
                batch.setdefault(events[k][1], []).append(events[k][2])
                k += 1
            for role, idx in batch.items():
                stamps = self.stamps[role][idx] + shift
                values = self.values[role]
                if isinstance(values, list):
                    for i, stamp in zip(idx, stamps, strict=True):
                        self._outlets[role].push_sample([str(values[i][0])],
                                                        timestamp=float(stamp))
                elif role == "eeg" and len(idx) == 1:
                    self._outlets[role].push_sample(values[idx[0]].astype(np.float32),
                                                    timestamp=float(stamps[0]))
                elif role == "eeg":
                    self._outlets[role].push_chunk(
                        np.ascontiguousarray(values[idx], dtype=np.float32), timestamp=stamps)
                else:
                    for row, stamp in zip(values[idx], stamps, strict=True):
                        self._outlets[role].push_sample(np.asarray(row, np.float64),
                                                        timestamp=float(stamp))
                if role == "eeg":
                    self.sent_eeg_s = float(stamps[-1])
        # a little rest after the last sample: the session decides the last trial
        eeg = self.parts["eeg"]
        fs = float(eeg["info"]["nominal_srate"][0])
        last = float(self.stamps["eeg"][-1])
        tail = np.zeros((int(_TAIL_S * fs), self.values["eeg"].shape[1]), np.float32)
        stamps = last + (1 + np.arange(tail.shape[0])) / fs
        for start in range(0, tail.shape[0], 8):
            wait_until(stamps[min(start + 7, len(stamps) - 1)])
            if not self._keep_behind(session):
                return
            self._outlets["eeg"].push_chunk(tail[start:start + 8],
                                            timestamp=stamps[start:start + 8] + shift)
            self.sent_eeg_s = float(stamps[start:start + 8][-1] + shift)

    def close(self) -> None:
        """Destroy the outlets."""
        self._outlets = {}


def _parts(run_dir: Path) -> list[Path]:
    parts = []
    k = 1
    while True:
        path = run_dir / ("recording.xdf" if k == 1 else f"recording-{k}.xdf")
        if not path.exists():
            break
        parts.append(path)
        k += 1
    return parts


def check_replayable(run_dir: Path) -> tuple[dict[str, Any], LabConfig, list[Path]]:
    """Refuse, before anything is written, a directory that holds no live session's
    recording; returns its stored run, its config and its recording parts."""
    path = run_store.check_existing(run_dir, option="live replay")
    with run_store.open_existing(run_dir) as store:
        stored = store.run()
    if stored["kind"] != "live":
        raise InputError(f"{run_dir}: a {stored['kind']!r} run, not a live session; give "
                         "the directory of a 'neurocoach live run'.")
    config = LabConfig.from_dict(stored["config"], where=str(path))
    parts = _parts(run_dir)
    if not parts:
        raise InputError(f"{run_dir}: no recording (recording.xdf) to replay; the session "
                         "ran with recording off.")
    return stored, config, parts


def replay_session(run_dir: Path, out: Path, speed: float = 1.0, **kwargs: Any) -> dict[str, Any]:
    """Replay the session of ``run_dir`` into the new run directory ``out``.

    Returns the replay's ``live.json`` (``{"stopped": True, "trials": n}`` for a
    session that did not complete) with the verdict, also written to
    :data:`REPLAY_FILENAME`: ``replay_of`` (the original directory), ``same_decisions``
    (whether every trial's decision equals the original's), ``n_trials``,
    ``n_original``, ``differing_trials`` and ``not_replayed``.
    """
    run_dir = Path(run_dir)
    stored, config, parts = check_replayable(run_dir)
    with run_store.open_existing(run_dir) as store:
        rows = store.live_trials(int(stored["run_id"]))  # (record, windows) per trial
        # each part's first EEG stamp, and the trial it began at
        saved = [store.load_checkpoint(int(stored["run_id"]), f"live_part_{n + 1}")
                 for n in range(len(parts))]
    original = [r for r, _ in rows]
    timing = {r["trial"]: r["reason"] for r in original if r["excluded"]
              and str(r.get("reason", "")).startswith(_TIMING_REASONS)}
    complete = (run_dir / RESULTS_FILENAME).exists()
    unrecorded: list[int] = []
    result: dict[str, Any] = {}
    # before the first part's outlets open: the player's lead before its first sample is
    # 5 s, which the session's first-run imports (about 3 s) would otherwise eat into
    import_before_the_loop()
    for n, part in enumerate(parts):
        first = None if saved[n] is None else float(saved[n][1]["first_eeg_stamp"])
        # where this part ends: the trial the next part began at (a stop or a crash ended
        # it), or the original's last trial if it never completed; None: its own end
        if n + 1 < len(parts):
            stop_after = None if saved[n + 1] is None else int(saved[n + 1][0])
        else:
            stop_after = None if complete else len(rows)
        player = RecordingPlayer(part, config, speed, first_stamp=first)
        player.open()
        # the first part starts the replay's session, each later one resumes it (its
        # stored config already names the replay's streams)
        session = LiveSession(out, None if n else player.replay_config(),
                              int(stored["rng_seed"]), resume=n > 0,
                              output_suffix=REPLAY_SUFFIX, record=False,
                              wait_for_listener=False, timing=timing,
                              stop_after=stop_after, **kwargs)
        feeder = threading.Thread(target=player.play, args=(session,), name="replay",
                                  daemon=True)
        feeder.start()
        stuck: dict[str, bool] = {}  # the watch's: whether it stopped the part, how
        threading.Thread(target=_stop_when_stuck, args=(player, session, stop_after, stuck),
                         name="replay-watch", daemon=True).start()
        result = session.run()
        feeder.join(timeout=5.0)
        player.close()
        if player.error is not None:
            raise player.error
        copied: list[int] = []
        if stop_after is not None and len(session.records) < stop_after:
            if stuck.get("read_all"):  # the recording ends before those trials
                copied = _copy_unrecorded(rows[len(session.records):stop_after], out)
                unrecorded += copied
            else:
                logger.warning("the replay's part %d stopped at trial %d with samples "
                               "unread: the original's later trials are not copied", n + 1,
                               len(session.records))
    if unrecorded:
        logger.warning("trials %s were committed but not recorded (a crash or a stop cut "
                       "the recording): taken from the original's store, not replayed",
                       trial_ranges(unrecorded))
    # a replay of a complete session that had to be stopped has diverged: its records
    # say up to where it agreed (the last part's copied trials are the original's)
    theirs = [(t["trial"], t["decision"]) for t in original]
    mine = [(r.trial, r.decision) for r in session.records] + [
        pair for pair in theirs if pair[0] in copied]
    verdict = {"replay_of": str(run_dir), "same_decisions": mine == theirs,
               "n_trials": len(mine), "n_original": len(theirs),
               "differing_trials": [t for (t, d), (_, o) in zip(mine, theirs) if d != o],
               "not_replayed": unrecorded}
    rd.write_json_exclusive(out / REPLAY_FILENAME, verdict)
    result.update(verdict)
    return result


def _stop_when_stuck(player: RecordingPlayer, session: LiveSession,
                     stop_after: int | None, stuck: dict[str, bool]) -> None:
    """Once the part is played, let ``session`` end by itself (its last trial, or
    ``stop_after``) for as long as it moves; stop it once it has stood still for
    :data:`_QUIET_S` with every sample sent read, or for :data:`_GRACE_S` in any case.

    A loaded machine reads a fast replay's samples, and fits its decoder, long after the
    player sent them: the wait is for the loop to stand still (no sample read, no trial
    committed, no fit under way), never a fixed time. A session that stands still with
    the data played waits for a trial the recording does not hold: it has diverged, or
    the original's last trials were never recorded (a crash or a stop cut the
    recording). ``stuck["read_all"]`` says, for a session it stopped, whether every
    sample sent had been read.
    """
    player.done.wait()
    seen, since = None, time.monotonic()
    while not session.finished.wait(_WATCH_S):
        now = session.progress()
        if now != seen or now[2]:
            seen, since = now, time.monotonic()
            continue
        read = session.last_read_stamp()
        read_all = (read is not None and player.sent_eeg_s is not None
                    and read >= player.sent_eeg_s - _READ_TOLERANCE_S)
        still_s = time.monotonic() - since
        if still_s >= (_QUIET_S if read_all else _GRACE_S):
            stuck["read_all"] = read_all
            logger.warning("the recording is played and the replay has stood still for "
                           "%.0f s at trial %d, %s; stopping it", still_s, now[1],
                           "every sample read" if read_all else "with samples unread")
            session.stop_event.set()
            return


def _copy_unrecorded(rows: list[tuple[dict, dict | None]], out: Path) -> list[int]:
    """Copy the original's trials ``rows`` (committed, never recorded) to ``out``'s store.

    A process killed mid-session commits each trial at once, while the recorder writes
    in chunks: the last trials before the crash can be in the store and not in the XDF.
    The next part resumed after them, so the replay takes them (their windows included:
    the learner is rebuilt from them) and says so in ``not_replayed``.
    """
    with run_store.open_existing(out) as store:
        run_id = int(store.run()["run_id"])
        for record, windows in rows:
            store.add_live_trial(run_id, record, windows)
    return [int(r["trial"]) for r, _ in rows]


def trial_ranges(trials: list[int]) -> str:
    """Trial numbers as runs: ``[3, 4, 5, 9]`` -> ``"3-5, 9"``."""
    runs: list[list[int]] = []
    for t in sorted(trials):
        if runs and t == runs[-1][1] + 1:
            runs[-1][1] = t
        else:
            runs.append([t, t])
    return ", ".join(f"{a}-{b}" if b > a else str(a) for a, b in runs)
