"""``neurocoach live run``: one online session against the lab's LSL streams.

:class:`LiveSession` connects the lab's streams (pinned by source id,
:mod:`neurocoach.bci.live.streams`), starts the XDF recording of everything it reads
and writes, opens the run store, and runs one thread's loop: pull what has arrived,
hand it to the paradigm (:mod:`~neurocoach.experiments.live.seed000`,
:mod:`~neurocoach.experiments.live.seed001`), which cuts each trial's window on the
LSL clock, decides, and lets its learner learn; commit the trial to the store; publish
the decision on ``neurocoach-decisions``. The robot moves only while this loop beats
its heartbeat (:class:`~neurocoach.robot.safety.SafeRobot`).

Faults never end the session: a stream that is lost and comes back, a marker the
protocol does not know, samples dropped or NaN inside a window, a decision that would
come after its deadline (never published), a decoder that raises (the trial abstains)
each exclude the trial they touch, with the reason, and are recorded in ``faults``.

Results: ``live.json`` in the run directory (``paradigm``, ``source``, ``rng_seed``,
``config``, ``versions``, ``trials``, ``latency_ms``, ``faults``, ``recording``), the
store ``run.sqlite`` (committed per trial: a run killed at any point resumes with
``--resume`` at its next trial with the same learner state), the recording
``recording.xdf`` (``recording-2.xdf``... for the parts after a resume) and the fitted
detectors (skops).
"""

from __future__ import annotations

import dataclasses
import logging
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach._validate import InputError
from neurocoach.bci.live.buffer import SampleBuffer
from neurocoach.bci.live.config import LabConfig
from neurocoach.bci.live.filters import channel_quality
from neurocoach.bci.live.outlets import MarkerOutlet, output_streams
from neurocoach.bci.live.recording import XDFRecorder
from neurocoach.bci.live.streams import PinnedInlet
from neurocoach.experiments.live.common import (
    StreamClock,
    TrialRecord,
    latency_summary,
    timing_description,
    wait_for_fit,
)
from neurocoach.store import run_dir as rd
from neurocoach.store import run_store

__all__ = ["KIND", "RESULTS_FILENAME", "LiveSession", "import_before_the_loop", "run_session"]

logger = logging.getLogger(__name__)

KIND = "live"
RESULTS_FILENAME = "live.json"
_STATUS_PERIOD_S = 0.2
_CLOCK_CHECK_PERIOD_S = 5.0
_IDLE_SLEEP_S = 0.0005
_FLUSH_S = 1.5  # the recorder's flush before the lab is told the end
# From a listener's connecting (wait_for_consumers returns) to its first sample, with
# liblsl's clock synchronisation: 1.14 s on loopback here (open_stream 0.50 s, the first
# time_correction 0.64 s). A cue sent sooner waits in its inlet and is acted on late
# (57 s of stream time at x50, when a trial waits 4 s for its move).
_LISTENER_READY_S = 1.5
_BUFFER_S = 300.0  # seconds of EEG kept: a window waits at most this long


#: What the operator page's timeline shows of each trial.
_TIMELINE_KEYS = ("trial", "phase", "decision", "reward", "excluded", "reason", "latency_ms",
                  "deadline_met")


def _recording_name(part: int) -> str:
    return "recording.xdf" if part == 1 else f"recording-{part}.xdf"


def import_before_the_loop() -> None:
    """Import now what the loop would import at its first save of a fitted decoder.

    skops.io's first import walks scikit-learn's estimators, which imports torch: about
    3 s on 2 cores with the GIL busy, in the loop's thread. At 50 times real time that
    was 150 s of stream, more than the inlet holds (120 s), and every session lost a
    stretch of samples there (found with a fault-handler dump of the stalled loop).
    """
    import skops.io  # noqa: F401


class LiveSession:
    """One live session in a run directory.

    Parameters
    ----------
    run_dir : Path
        A new run directory, or (``resume``) one a stopped session wrote.
    config : LabConfig or None
        The lab (ignored on resume: the stored one is used).
    rng_seed : int
        The session's random streams (ignored on resume).
    resume : bool
    output_suffix : str
        Appended to the output streams' names (a replay's are ``-replay``).
    record : bool
        Record the session as XDF.
    robot_factory : callable, optional
        ``() -> RobotArm`` for the paradigm's robot (default: its simulated one).
    on_status : callable, optional
        Called with the status snapshot five times a second (the operator page).
    wait_for_listener : bool
        Wait (up to 10 s) for the participant's screen or the robot's display to listen
        before the first cue (a replay needs none).
    timing : dict of int to str, optional
        A replay's: the trials the original excluded for their timing (late, a marker
        that did not come in time, an unknown marker: which trial it hits depends on
        how the streams' chunks interleaved), with the reason. Deadlines and timeouts
        are then not measured but taken from the original (its machine's timing is not
        the replay's), so every other trial is decided as the original decided it.
    stop_after : int, optional
        Stop (as an operator would) once the store holds this many trials: a replay of
        a session that was stopped or crashed stops where its next part resumed.
    """

    def __init__(self, run_dir: Path, config: LabConfig | None, rng_seed: int = 0, *,
                 resume: bool = False, output_suffix: str = "", record: bool = True,
                 robot_factory: Callable[[], Any] | None = None,
                 on_status: Callable[[dict[str, Any]], None] | None = None,
                 wait_for_listener: bool = True, timing: dict[int, str] | None = None,
                 stop_after: int | None = None) -> None:
        self.run_dir = Path(run_dir)
        self.resume = resume
        self.output_suffix = output_suffix
        self.record = record
        self.robot_factory = robot_factory
        self.on_status = on_status
        self.wait_for_listener = wait_for_listener
        self.timing = timing
        self.stop_after = stop_after
        self.stop_event = threading.Event()
        self.pause_event = threading.Event()
        #: Set when :meth:`run` has returned (complete, stopped or failed).
        self.finished = threading.Event()
        #: Set when the loop begins to read the streams (what came before is unseen).
        self.reading = threading.Event()
        if resume:
            path = run_store.check_existing(self.run_dir)
            if (self.run_dir / RESULTS_FILENAME).exists():
                raise InputError(f"--resume {self.run_dir}: the session is complete "
                                 f"({RESULTS_FILENAME} exists); nothing to resume.")
            self.store = run_store.open_existing(self.run_dir)
            stored = self.store.run()
            if stored["kind"] != KIND:
                self.store.close()
                raise InputError(f"--resume {self.run_dir}: a {stored['kind']!r} run, not a "
                                 "live session.")
            self.config = LabConfig.from_dict(stored["config"], where=str(path))
            self.rng_seed = int(stored["rng_seed"])
            self.run_id = int(stored["run_id"])
        else:
            if config is None:
                raise InputError("config is required for a new session.")
            self.config, self.rng_seed = config, int(rng_seed)
            self.store = run_store.create(self.run_dir, (KIND, config.to_dict(),
                                                         self.rng_seed))
            self.run_id = int(self.store.run()["run_id"])
        self.records: list[TrialRecord] = []
        self.faults: list[dict[str, Any]] = list(self.store.live_faults(self.run_id))
        self._status_lock = threading.Lock()
        self._status: dict[str, Any] = {}
        self._status_input = None
        self._status_ready = threading.Event()
        self._status_quit = threading.Event()
        self._learner_summary: dict[str, Any] = {}
        self._watched = -1e9  # when status() was last asked for
        self.detailed_status = False  # channel quality and traces in every snapshot
        self._latencies: list[float] = []
        self._screen_lock = threading.Lock()
        self._screen_log: list[dict[str, Any]] = []  # what the participant's screen draws
        self._screen_next_id = 0
        self.robot = None
        self.recordings: list[str] = []
        self.buffer_s = _BUFFER_S

    # ------------------------------------------------------------- for paradigms
    def local_clock(self) -> float:
        """The local LSL clock, s."""
        from mne_lsl.lsl import local_clock

        return local_clock()

    @property
    def replaying(self) -> bool:
        """A replay: timeouts come from the original (:meth:`timed_out`)."""
        return self.timing is not None

    def timed_out(self, trial: int, waited_s: float, limit_s: float) -> str | None:
        """Whether a trial's wait has timed out, and why (None: keep waiting).

        Live: once ``waited_s`` passes ``limit_s``. In a replay: when, and only when, the
        original excluded that trial for it (with the original's reason).
        """
        if self.timing is None:
            return "timeout" if waited_s > limit_s else None
        reason = self.timing.get(trial)
        return reason if reason and not reason.startswith("late") else None

    def order_excluded(self, trial: int, reason: str) -> bool:
        """Whether a fault that arrived while ``trial`` was under way excludes it.

        Some faults (an unknown marker) exclude whichever trial is under way when the
        loop reads them, and that depends on how the streams' chunks interleaved. Live:
        always. In a replay: when, and only when, the original excluded that trial for
        the same reason (``reason``'s words before its first quote).
        """
        if self.timing is None:
            return True
        return str(self.timing.get(trial, "")).startswith(reason.split("'")[0])

    def original_reason(self, trial: int, kind: str | tuple[str, ...]) -> str | None:
        """A replay's: the original's reason for excluding ``trial``, if it starts with
        ``kind`` (or one of them); None live, or when the original did not."""
        if self.timing is None:
            return None
        reason = self.timing.get(trial)
        return reason if reason and reason.startswith(kind) else None

    def last_read_stamp(self) -> float | None:
        """The EEG stream's time stamp of the last sample the loop read (None: none yet)."""
        buffer = getattr(self, "buffer", None)  # made when the streams connect
        return None if buffer is None else buffer.last_stamp

    def progress(self) -> tuple[int, int, bool]:
        """What the loop has done so far: ``(samples read, trials committed, fitting)``.

        A replay waits while this moves (a loaded machine reads a fast replay's samples
        long after they were sent), and stops a session only once it stands still.
        """
        buffer = getattr(self, "buffer", None)  # made when the streams connect
        fitting = getattr(getattr(self, "paradigm", None), "fitting_thread", None)
        return (0 if buffer is None else int(buffer.n_received), len(self.records),
                fitting is not None and fitting.is_alive())

    def stream_now(self) -> float | None:
        """The EEG stream's time now (its clock advanced from the last sample received)."""
        if self.buffer.last_stamp is None:
            return None
        return self.clock.to_stream(self.local_clock())

    def fault(self, kind: str, detail: str, action: str) -> None:
        """Record a fault: what happened, when, and what the loop did about it."""
        entry = {"kind": kind, "detail": detail, "action": action,
                 "local_time_s": round(self.local_clock(), 6),
                 "trial": len(self.records)}
        self.faults.append(entry)
        self.store.add_live_fault(self.run_id, entry)
        logger.warning("%s: %s (%s)", kind, detail, action)

    def cue(self, text: str, stamp_s: float | None = None, kind: str = "cue") -> None:
        """Publish a protocol cue, stamped on the EEG stream's time base.

        Parameters
        ----------
        text : str
        stamp_s : float, optional
            When it is due, on the EEG stream's clock; by default now. Every cue keeps
            the EEG's time base, so a recording holds them on one clock: the local clock
            for an amplifier, the virtual lab's own time at ``--speed`` above 1.
        kind : str
            What the participant's screen makes of it (``"end"`` for the last).
        """
        if stamp_s is None:
            stamp_s = self.clock.to_stream(self.local_clock())
        self._cues.push(text, timestamp=stamp_s)
        self._to_screen(kind, text, self.clock.to_local(stamp_s))

    def _to_screen(self, kind: str, text: str, due_local_s: float) -> None:
        """Log an event for the participant's screen (the page polls the log)."""
        with self._screen_lock:
            self._screen_log.append({"id": self._screen_next_id, "kind": kind, "text": text,
                                     "due_local_s": due_local_s})
            self._screen_next_id += 1
            if len(self._screen_log) > 500:
                del self._screen_log[:100]

    def screen_events(self, after: int = -1) -> dict[str, Any]:
        """The screen's events after id ``after``, each with ``due_in_ms`` from now."""
        now = self.local_clock()
        with self._screen_lock:
            events = [dict(e) for e in self._screen_log if e["id"] > after]
        for e in events:
            e["due_in_ms"] = 1e3 * (e.pop("due_local_s") - now)
        return {"paradigm": self.config.paradigm, "events": events,
                "stopped": self.stop_event.is_set() or self.finished.is_set()}

    def screen_drawn(self, event_id: int, text: str, delay_s: float = 0.0) -> float | None:
        """Stamp a cue the participant's screen drew on ``neurocoach-screen``.

        The stamp is when the page's frame showed it: the report's arrival on the local
        clock less ``delay_s``, the page's own count from its frame to its report.
        """
        screen = getattr(self, "_screen", None)
        if screen is None:
            return None
        return screen.push({"id": int(event_id), "drawn": text},
                           timestamp=self.local_clock() - max(0.0, float(delay_s)))

    def exclude(self, record: TrialRecord, reason: str,
                windows: dict[str, np.ndarray] | None = None) -> None:
        """Commit and publish a trial that is not decided on, with its reason."""
        record.excluded, record.reason, record.decision, record.reward = True, reason, None, None
        self._commit(record, windows)

    def finish(self, record: TrialRecord, last_index: int | None,
               windows: dict[str, np.ndarray] | None = None) -> bool:
        """Commit and publish a decided trial; False (excluded, not published) when late.

        ``last_index`` is the running index of the window's last sample (None for a
        trial that is not decided on: calibration). The latency runs from that sample's
        time stamp (on the local clock) to the push of the decision; ``processing_ms``
        from its arrival at the loop (what the loop itself costs, without the source's
        packets and the transport).
        """
        deadline_s = self.config.protocol.deadline_s
        last_sample_stamp = None if last_index is None else self.buffer.stamp(last_index)
        if last_index is not None:
            record.extra["arrival_local_s"] = self.buffer.arrival(last_index)
        if last_sample_stamp is not None:
            ready = self.clock.to_local(last_sample_stamp)
            late = self.local_clock() - ready
            if self.timing is not None:  # a replay: the original's timing decides
                is_late = str(self.timing.get(record.trial, "")).startswith("late")
            else:
                is_late = late > deadline_s
            if is_late:
                self.fault("late", f"trial {record.trial}: the window was ready "
                           f"{1e3 * late:.0f} ms ago, past the {1e3 * deadline_s:.0f} ms "
                           "deadline", "no decision published; the trial is excluded")
                record.latency_ms, record.deadline_met = 1e3 * late, False
                self.exclude(record, "late: the decision would miss its deadline", windows)
                return False
        self._commit(record, windows, ready_local=None if last_sample_stamp is None
                     else self.clock.to_local(last_sample_stamp))
        return True

    def _commit(self, record: TrialRecord, windows, ready_local: float | None = None) -> None:
        """Publish the record, then commit it to the store (before the next trial)."""
        if ready_local is not None:  # latency: up to this push
            now = self.local_clock()
            record.latency_ms = 1e3 * (now - ready_local)
            record.deadline_met = record.latency_ms <= 1e3 * self.config.protocol.deadline_s
            arrived = record.extra.pop("arrival_local_s", None)
            record.extra["processing_ms"] = None if arrived is None or np.isnan(arrived) \
                else 1e3 * (now - arrived)
            self._latencies.append(record.latency_ms)
        row = record.to_dict()
        self._decisions.push({k: row[k] for k in ("trial", "phase", "decision", "reward",
                                                  "latency_ms", "excluded", "reason")})
        self.store.add_live_trial(self.run_id, row, windows)
        self.records.append(record)
        self._summary_due = True  # after the paradigm's learner has learnt from it

    def save_detector_path(self, name: str) -> Path:
        """Where a fitted detector of the session goes (``<name>.skops``)."""
        return self.run_dir / f"{name}.skops"

    def move_robot(self, target: Any, trial: int, phase: str) -> bool:
        """Command the robot (through its safety gate) and tell the lab; False if refused."""
        ok = self.robot is not None and self.robot.move(target)
        if ok:
            stamp = self._robot_out.push({"move": target, "trial": trial, "phase": phase})
            self._to_screen("move", str(target), stamp)
        else:
            self.fault("robot refused", f"move to {target!r} for trial {trial}",
                       "the robot is stopped or the heartbeat is stale: trial not run")
        return ok

    def stop(self, reason: str = "operator") -> None:
        """Halt the robot at once and end the session after the current loop turn."""
        if self.robot is not None:
            self.robot.stop(reason)
            stamp = self._robot_out.push({"halt": reason})
            self._to_screen("halt", reason, stamp)
        self.stop_event.set()

    # ------------------------------------------------------------------ running
    def _connect(self) -> None:
        from neurocoach.experiments.live.paradigms import make_paradigm

        self.inputs = {role: PinnedInlet(role, spec, self.config.stream_timeout_s)
                       for role, spec in self.config.streams.items()}
        try:
            for inlet in self.inputs.values():
                inlet.connect()
        except InputError:
            for inlet in self.inputs.values():
                inlet.close()
            raise
        eeg = self.inputs["eeg"].info
        self.clock = StreamClock.from_info(eeg)
        self.sfreq_hz = float(eeg.sfreq)
        if self.sfreq_hz <= 0:
            raise InputError(f"stream {eeg.name}: no nominal rate; an EEG stream needs one.")
        names = eeg.get_channel_names() or [f"ch{i}" for i in range(eeg.n_channels)]
        self.paradigm = make_paradigm(self.config, self.rng_seed, self)
        wanted = self.paradigm.channels
        missing = [c for c in wanted if c not in names]
        if missing:
            raise InputError(f"stream {eeg.name} has no channel {missing[0]!r}; it has "
                             f"{names}. Name the channels in the lab config's 'channels'.")
        self.picks = np.array([names.index(c) for c in wanted])
        self.channel_names = list(wanted)
        self.buffer = SampleBuffer(len(wanted), 1.0 / self.sfreq_hz, self.buffer_s)
        suffix = self.output_suffix
        outs = output_streams(suffix)
        self._decisions = MarkerOutlet(outs["decisions"])
        # stamped on the EEG's time base, which their description declares (as the
        # virtual lab's streams do), so that a recording maps them as it maps the EEG
        clock = self.clock
        self._cues = MarkerOutlet(outs["cues"], lambda info: timing_description(info, clock))
        self._robot_out = MarkerOutlet(outs["robot"])
        self._screen = MarkerOutlet(outs["screen"])
        self.source = {role: {"name": i.info.name, "type": i.info.stype,
                              "source_id": i.info.source_id, "host": i.info.hostname,
                              "uid": i.info.uid, "sfreq_hz": float(i.info.sfreq),
                              "n_channels": int(i.info.n_channels)}
                       for role, i in self.inputs.items()}
        self.source["timing"] = {"speed": self.clock.speed}
        self._protocol = dict(dataclasses.asdict(self.config.protocol), speed=self.clock.speed)
        self.source["outputs"] = outs
        if self.paradigm.needs_robot:
            from neurocoach.robot.safety import SafeRobot

            arm = self.robot_factory() if self.robot_factory else self.paradigm.make_robot()
            self.robot = SafeRobot(arm)

    def _start_recording(self) -> None:
        part = 1
        while (self.run_dir / _recording_name(part)).exists():
            part += 1
        self.recordings = [_recording_name(p) for p in range(1, part + 1)]
        self.part = part
        if not self.record:
            self.recordings = [r for r in self.recordings[:-1]]
            self.recorder = None
            return
        ids = [spec.source_id for spec in self.config.streams.values()]
        ids += list(output_streams(self.output_suffix).values())
        self.recorder = XDFRecorder(self.run_dir / _recording_name(part), ids)
        self.recorder.start()

    def run(self) -> dict[str, Any]:
        """Run the session to its end; write and return ``live.json``."""
        try:
            return self._run()
        finally:
            self.finished.set()

    def _run(self) -> dict[str, Any]:
        import_before_the_loop()
        self._connect()
        for inlet in self.inputs.values():  # what came before the session: unseen
            inlet.flush()
        try:
            stored = self.store.live_trials(self.run_id)
            if stored:
                self.records = [TrialRecord.from_dict(r) for r, _ in stored]
                self.paradigm.restore(stored)
                logger.info("resuming at trial %d", len(self.records))
            listening_since = self._wait_for_listener()
            self._start_recording()
            if listening_since is not None:
                # and what came while the listener synchronised (a backlog's stamps would
                # run a first command's timeout out at once); a replay, which has no
                # listener, keeps what its player sent while the session restored
                time.sleep(max(0.0, listening_since + _LISTENER_READY_S - time.monotonic()))
                for inlet in self.inputs.values():
                    inlet.flush()
            self._loop()
            if getattr(self, "recorder", None) is not None:
                # the recorder writes in chunks: give it the last trial's samples before
                # the lab stops on "complete"
                self._linger(_FLUSH_S)
            self.cue("complete", kind="end")
            self._decisions.push({"event": "complete"})
            self._linger(0.2)  # the screen's report that it drew the end (the recorder's
            # stop then waits for its pull of what came before it)
        finally:
            wait_for_fit(self.paradigm.fitting_thread)  # a stop may come while it saves
            if self.robot is not None:
                self.robot.close()
            if getattr(self, "recorder", None) is not None:
                self.recorder.stop()
            for inlet in self.inputs.values():
                inlet.close()
        if self.stop_event.is_set() and not self.paradigm.done():
            self.store.close()
            return {"stopped": True, "trials": len(self.records)}
        result = self._results()
        rd.write_json_exclusive(self.run_dir / RESULTS_FILENAME, result)
        self.store.set_status(self.run_id, "complete")
        self.store.close()
        return result

    def _linger(self, seconds: float) -> None:
        """Wait after the loop, still beating the robot's heartbeat: its last move ends
        as commanded (or :meth:`SafeRobot.close` halts it), not on a lost heartbeat."""
        end = time.monotonic() + seconds
        while (left := end - time.monotonic()) > 0:
            if self.robot is not None and not self.stop_event.is_set():
                self.robot.beat()
            time.sleep(min(left, 0.05))

    def _wait_for_listener(self) -> float | None:
        """Wait for the screen or the robot's display to listen (before our own recorder
        does: it would count as a listener); ``time.monotonic()`` when it did, or None."""
        if not self.wait_for_listener:
            return None
        listener = self._robot_out if self.paradigm.needs_robot else self._cues
        if listener.wait_for_consumers(min(10.0, self.config.stream_timeout_s)):
            return time.monotonic()
        self.fault("no listener", f"nothing listens to {listener.name}",
                   "the session starts anyway; cues or moves may go unseen")
        return None

    def _loop(self) -> None:
        switch = sys.getswitchinterval()
        sys.setswitchinterval(0.0005)  # the loop gets the GIL back within 0.5 ms
        try:
            self._run_loop()
        finally:
            sys.setswitchinterval(switch)

    def _run_loop(self) -> None:
        next_status = next_clock = 0.0
        self._summary_due = True
        status = threading.Thread(target=self._status_worker, name="status", daemon=True)
        status.start()
        eeg_in = self.inputs["eeg"]
        last_eeg_wall = time.monotonic()
        stalled = False
        self.reading.set()
        while not self.paradigm.done() and not self.stop_event.is_set():
            if self.stop_after is not None and len(self.records) >= self.stop_after:
                self.stop_event.set()
                break
            if self.robot is not None:
                self.robot.beat()
            busy = False
            for role, inlet in self.inputs.items():
                for event in inlet.events():
                    action = ("trials touching the gap are excluded; waiting for it"
                              if event.kind == "lost" else "resumed")
                    self.fault(f"{role} {event.kind}", event.detail, action)
                    if event.kind == "recovered" and role == "eeg":
                        self.clock = StreamClock.from_info(inlet.info)
                    self.paradigm.on_stream_event(role, event.kind)
            x, t = eeg_in.pull()
            if len(t):
                if self.buffer.n_received == 0:  # where this part's data begins
                    self.store.save_checkpoint(
                        self.run_id, f"live_part_{self.part}", len(self.records),
                        {"first_eeg_stamp": np.array(float(t[0]))})
                busy = True
                last_eeg_wall = time.monotonic()
                if stalled:
                    stalled = False
                    self.fault("eeg resumed", "samples flow again", "continuing")
                picked = x[:, self.picks]
                self.buffer.extend(picked, t, self.local_clock())
                self.paradigm.on_eeg(picked, t)
            elif not stalled and time.monotonic() - last_eeg_wall > self.config.lost_after_s:
                stalled = True
                self.fault("eeg stalled", f"no sample for {self.config.lost_after_s:g} s",
                           "no decision on stale data; waiting")
            for role in ("markers", "tracker"):
                if role not in self.inputs:
                    continue
                values, stamps = self.inputs[role].pull()
                if len(stamps):
                    busy = True
                    if role == "markers":
                        self.paradigm.on_markers(list(values), stamps)
                    else:
                        self.paradigm.on_tracker(values, stamps)
            if not self.pause_event.is_set():
                self.paradigm.poll(self.local_clock())
            if self._summary_due:
                self._summary_due = False
                self._learner_summary = self.paradigm.learner_summary()
            now = time.monotonic()
            if now >= next_clock:
                next_clock = now + _CLOCK_CHECK_PERIOD_S
                self._check_clocks()
            if now >= next_status:
                next_status = now + _STATUS_PERIOD_S
                self._publish_status()
            if not busy:
                time.sleep(_IDLE_SLEEP_S)
        self._status_quit.set()
        status.join(timeout=1.0)

    def _check_clocks(self) -> None:
        for role, inlet in self.inputs.items():
            for warning in inlet.clock_report().warnings():
                key = f"{role}: {warning.split(' (')[0]}"
                if not any(f["kind"] == "clock" and f["detail"].startswith(key.split(":")[0])
                           and warning.split(" ")[1] in f["detail"] for f in self.faults[-20:]):
                    self.fault("clock", f"{role}: {warning}", "reported; timing kept")

    # ------------------------------------------------------------------ status
    def status(self) -> dict[str, Any]:
        """The latest status snapshot (a copy, without traces), as ``GET /api/status``
        answers."""
        self._watched = time.monotonic()
        with self._status_lock:
            snapshot = dict(self._status)
        snapshot.pop("traces", None)
        if snapshot:
            now = self.local_clock()
            with self._screen_lock:
                recent = [dict(e) for e in self._screen_log[-12:]]
            for e in recent:  # the protocol's windows as they pass, on the page's clock
                e["ago_ms"] = 1e3 * (now - e.pop("due_local_s"))
            snapshot["cues"] = recent
            # the controls' effect at once, not at the loop's next snapshot (or never, once
            # the loop has ended)
            snapshot["paused"] = self.pause_event.is_set()
            snapshot["stopped"] = self.stop_event.is_set()
            snapshot["finished"] = self.finished.is_set()
        return snapshot

    def traces(self) -> dict[str, Any]:
        """The last 2 s of every channel (``names``, ``rate_hz``, ``uv``, ``stream_time_s``),
        as ``GET /api/traces`` answers."""
        self._watched = time.monotonic()
        with self._status_lock:
            traces = self._status.get("traces") or {"names": [], "rate_hz": None, "uv": []}
            return dict(traces, stream_time_s=self._status.get("stream_time_s"))

    def _publish_status(self) -> None:
        """Hand the status thread what it needs (cheap copies): the loop never waits."""
        lat = np.asarray(self._latencies[-1000:], float)
        last = self.records[-1] if self.records else None
        snapshot = {
            "paradigm": self.config.paradigm,
            "phase": self.paradigm.phase,
            "trial": len(self.records),
            "n_trials": self.config.calibration_trials + self.config.online_trials,
            "last_decision": None if last is None else last.to_dict(),
            "latency_ms": {"last": float(lat[-1]) if lat.size else None,
                           "p50": float(np.percentile(lat, 50)) if lat.size else None,
                           "p99": float(np.percentile(lat, 99)) if lat.size else None,
                           "deadline": 1e3 * self.config.protocol.deadline_s,
                           "recent": lat[-200:].tolist()},
            "faults": self.faults[-50:],
            "trials": [{k: getattr(r, k) for k in _TIMELINE_KEYS}
                       for r in self.records[-60:]],
            "learner": self._learner_summary,
            "protocol": self._protocol,
            "paused": self.pause_event.is_set(),
            "stopped": self.stop_event.is_set(),
            "stream_time_s": self.buffer.last_stamp,
            "robot": None if self.robot is None else {
                "moving": self.robot.moving, "stopped": self.robot.stopped,
                "halts": [h.reason for h in self.robot.halts[-5:]]},
        }
        x, stamps = self.buffer.latest(int(2 * self.sfreq_hz))
        with self._status_lock:
            self._status_input = (snapshot, x, stamps)
        self._status_ready.set()

    def _status_worker(self) -> None:
        """The status thread: channel quality and the view's callback, off the loop."""
        while not self._status_quit.is_set():
            if not self._status_ready.wait(0.2):
                continue
            self._status_ready.clear()
            with self._status_lock:
                snapshot, x, stamps = self._status_input
            try:
                if self.detailed_status or time.monotonic() - self._watched < 2.0:
                    # a page watches: the channels' quality and traces (else spare the GIL)
                    snapshot = dict(snapshot, channels=self._channel_status(x, stamps),
                                    traces=self._traces(x))
                with self._status_lock:
                    self._status = snapshot
                if self.on_status is not None:
                    self.on_status(snapshot)
            except Exception as err:  # noqa: BLE001 (a view must never stop the loop)
                logger.warning("status view failed: %s", err)

    def _traces(self, x: np.ndarray) -> dict[str, Any]:
        """The last 2 s of every channel, decimated to about 100 points a second, µV."""
        step = max(1, int(round(self.sfreq_hz / 100)))
        y = x[:, ::step] * 1e6
        return {"names": self.channel_names, "rate_hz": self.sfreq_hz / step,
                "uv": np.round(np.nan_to_num(y), 2).tolist()}

    def _channel_status(self, x: np.ndarray, stamps: np.ndarray) -> list[dict[str, Any]]:
        quality = channel_quality(x, self.channel_names, self.sfreq_hz,
                                  line_freq_hz=self.config.line_freq_hz)
        span = float(stamps[-1] - stamps[0]) if stamps.size > 1 else 0.0
        rate = (stamps.size - 1) / span if span > 0 else None
        return [{"name": q.name, "flags": q.flags, "rms_uv": q.rms_uv,
                 "rate_hz": rate, "nominal_hz": self.sfreq_hz} for q in quality]

    # ------------------------------------------------------------------ results
    def _results(self) -> dict[str, Any]:
        return {
            "paradigm": self.config.paradigm,
            "source": self.source,
            "rng_seed": self.rng_seed,
            "config": self.config.to_dict(),
            "versions": rd.versions(),
            "trials": [r.to_dict() for r in self.records],
            "latency_ms": latency_summary(self.records),
            "faults": self.faults,
            "recording": self.recordings[0] if self.recordings else None,
            "recording_parts": self.recordings,
            "learner": self.paradigm.learner_summary(),
            "summary": self.paradigm.summary(self.records),
        }


def run_session(run_dir: Path, config: LabConfig | None, rng_seed: int = 0, *,
                resume: bool = False, **kwargs: Any) -> dict[str, Any]:
    """Run (or resume) a live session in ``run_dir``; ``live.json``'s contents."""
    return LiveSession(run_dir, config, rng_seed, resume=resume, **kwargs).run()
