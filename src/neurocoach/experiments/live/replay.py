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
           "replay_session"]

logger = logging.getLogger(__name__)

#: Appended to the source ids and output names of a replay.
REPLAY_SUFFIX = "-replay"
#: The replay's verdict, beside its ``live.json``: ``replay_of``, ``same_decisions``,
#: ``n_trials``, ``n_original``, ``differing_trials``, ``not_replayed``.
REPLAY_FILENAME = "replay.json"
_TAIL_S = 2.0  # stream time played after the last recorded sample (rest, no trial)
_LEAD_S = 5.0  # the replay's first sample goes out this long after its streams appear
_GRACE_S = 10.0  # wall time a replay may wait for its last decisions after the data ends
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


def _declared_speed(stream: dict) -> float:
    try:
        node = stream["info"]["desc"][0]["neurocoach"][0]
        return float(node["speed"][0])
    except (KeyError, IndexError, TypeError, ValueError):
        return 1.0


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
        streams = _stream_by_source(load_recording(path))
        self.parts: dict[str, dict] = {}
        for role, spec in config.streams.items():
            if spec.source_id not in streams:
                raise InputError(f"{path}: no recorded stream with source_id "
                                 f"{spec.source_id!r} ({role}); it cannot be replayed.")
            self.parts[role] = streams[spec.source_id]
        self.speed = float(_declared_speed(self.parts["eeg"])) * check_float(
            "speed", speed, min_value=0.01, max_value=10_000.0)
        self.config = config
        self.done = threading.Event()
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
                timing_description(out, self.clock)
            self._outlets[role] = StreamOutlet(out)

    def play(self) -> None:
        """Push every recorded sample at its time (blocking); sets :attr:`done` at the end."""
        from mne_lsl.lsl import local_clock

        events = sorted((float(stamp), role, i) for role, stamps in self.stamps.items()
                        for i, stamp in enumerate(stamps))
        shift = self.clock.origin_stream_s - self.first

        def wait_until(stamp: float) -> None:  # a recorded stamp's local time
            target = self.clock.to_local(stamp + shift)
            time.sleep(max(0.0, target - local_clock()))

        k = 0
        while k < len(events):
            wait_until(events[k][0])
            due = self.clock.to_stream(local_clock()) - shift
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
        # a little rest after the last sample: the session decides the last trial
        eeg = self.parts["eeg"]
        fs = float(eeg["info"]["nominal_srate"][0])
        last = float(self.stamps["eeg"][-1])
        tail = np.zeros((int(_TAIL_S * fs), self.values["eeg"].shape[1]), np.float32)
        stamps = last + (1 + np.arange(tail.shape[0])) / fs
        for start in range(0, tail.shape[0], 8):
            wait_until(stamps[min(start + 7, len(stamps) - 1)])
            self._outlets["eeg"].push_chunk(tail[start:start + 8],
                                            timestamp=stamps[start:start + 8] + shift)
        self.done.set()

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

    Returns the replay's ``live.json`` with ``replay_of`` (the original directory),
    ``same_decisions`` (whether every trial's decision equals the original's) and
    ``not_replayed``; the verdict is also written to :data:`REPLAY_FILENAME`.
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
        # a part that a stop or a crash ended: the next part began at this trial
        stop_after = None if n + 1 >= len(parts) or saved[n + 1] is None else \
            int(saved[n + 1][0])
        player = RecordingPlayer(part, config, speed, first_stamp=first)
        player.open()
        # the first part starts the replay's session, each later one resumes it (its
        # stored config already names the replay's streams)
        session = LiveSession(out, None if n else player.replay_config(),
                              int(stored["rng_seed"]), resume=n > 0,
                              output_suffix=REPLAY_SUFFIX, record=False,
                              wait_for_listener=False, timing=timing,
                              stop_after=stop_after, **kwargs)
        feeder = threading.Thread(target=player.play, name="replay", daemon=True)
        feeder.start()

        def stop_when_played(player=player, session=session, last=n == len(parts) - 1) -> None:
            player.done.wait()
            time.sleep(1.0)  # the last window's decision
            if not last or not complete:  # the original stopped here too
                session.stop_event.set()
                return
            # the original completed: so must the replay, once its data is played; one
            # that still waits has diverged (it stops, and its decisions say where)
            if not session.finished.wait(_GRACE_S):
                logger.warning("the recording is played and the replay still waits for a "
                               "trial; stopping it (its decisions differ from the original's)")
                session.stop_event.set()
        threading.Thread(target=stop_when_played, daemon=True).start()
        result = session.run()
        feeder.join(timeout=5.0)
        player.close()
        if stop_after is not None and len(session.records) < stop_after:
            unrecorded += _copy_unrecorded(rows[len(session.records):stop_after], out)
    if unrecorded:
        logger.warning("trials %s were committed but not recorded (a crash cut the "
                       "recording): taken from the original's store, not replayed",
                       _ranges(unrecorded))
    # a replay of a complete session that had to be stopped has diverged: its records
    # say up to where it agreed
    mine = [(r.trial, r.decision) for r in session.records]
    theirs = [(t["trial"], t["decision"]) for t in original]
    verdict = {"replay_of": str(run_dir), "same_decisions": mine == theirs,
               "n_trials": len(mine), "n_original": len(theirs),
               "differing_trials": [t for (t, d), (_, o) in zip(mine, theirs) if d != o],
               "not_replayed": unrecorded}
    rd.write_json_exclusive(out / REPLAY_FILENAME, verdict)
    result.update({k: verdict[k] for k in ("replay_of", "same_decisions", "not_replayed")})
    return result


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


def _ranges(trials: list[int]) -> str:
    return f"{trials[0]}-{trials[-1]}" if len(trials) > 1 else str(trials[0])
