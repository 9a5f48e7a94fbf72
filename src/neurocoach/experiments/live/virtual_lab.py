"""``neurocoach live virtual-lab``: simulated people published as a lab's LSL streams.

The embedded default lab. Started first (in another terminal), it plays what an
amplifier, a stimulus screen, a motion tracker and a ball sensor would send, from the
simulated people of the offline studies, and reacts to the session's cues and robot
commands as the people would:

* **seed 000** (7 channels at 200 Hz): an expert of seed 000's panel
  (:func:`neurocoach.experiments.seed000.study.make_panel`) stands at the box. On the
  cue ``state/<k>`` the box is set (``state/<k>/<distance_m>/<tilt_rad>/<pan_rad>``);
  on ``fixation`` the expert's next throw starts: the fixation cross, the go cue after
  ``fixation_s``, the throw after ``mpe_s`` (the tracker's sample and ``release``), the
  ball sensor's ``outcome/hit|miss`` (sent at the release: the simulated physics knows
  at once), and the trial's EEG from the simulator (ERD/ERS, and an ErrP after a miss,
  :func:`neurocoach.bci.source.simulated_recordings`); rest EEG between trials.
* **seed 001** (32 channels at 256 Hz): an observer of the seed-001 simulator
  (participant P1: SNR 8, chooses the 4th basket) watches the robot. On each
  ``neurocoach-robot`` command the screen shows the move 1.5 s later (``move/<b>`` at
  its onset) and the observer's EEG answers it
  (:class:`neurocoach.eeg.simulate_seed001.Seed001Observer`): judged against the centre
  basket in calibration, against the chosen one after (``chosen/<k>`` is sent when the
  online phase starts, for the session's summary only). A move's marker carries the
  command's trial (``move/<b>/<trial>``), so a late one is never taken for the next.

Streams: ``neurocoach-lab-eeg`` (``EEG``), ``neurocoach-lab-markers`` (``Markers``),
``neurocoach-lab-tracker`` (``MoCap``, seed 000), each pinned by a source id equal to
its name. ``--speed X`` plays X times faster than real time: the EEG stream's
description declares its time base (:class:`~neurocoach.experiments.live.common.StreamClock`),
so the session measures its latency in real seconds. The lab ends when the session
publishes ``{"event": "complete"}``.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import queue
import threading
import time
from typing import Any

import numpy as np

from neurocoach._random import keyed_generator
from neurocoach._validate import check_float, check_int, check_option
from neurocoach.bci.live.config import PARADIGMS, SIZES, TRIALS, VIRTUAL_LAB, StreamSpec
from neurocoach.bci.live.outlets import output_streams
from neurocoach.bci.live.streams import PinnedInlet
from neurocoach.bci.lsl import THROW_CHANNELS, throw_vector
from neurocoach.bci.source import simulated_recordings
from neurocoach.eeg.simulate import DEFAULT_PARAMS, SEED000_CHANNELS, simulate_trials
from neurocoach.eeg.simulate_seed001 import (
    SEED001_CHANNELS,
    SEED001_DEFAULT,
    Seed001Observer,
    draw_session,
    draw_subject_seed001,
)
from neurocoach.experiments.live.common import StreamClock, timing_description
from neurocoach.experiments.seed000.study import (
    Seed000Config,
    make_panel,
    session_configuration,
)
from neurocoach.experiments.seed001.simulation import SIM_PARTICIPANTS

__all__ = ["VirtualLab"]

logger = logging.getLogger(__name__)

_SHOW_DELAY_S = 0.05  # from a robot command to the screen starting the move


class VirtualLab:
    """Simulated people, an amplifier, a screen and sensors as live LSL streams.

    Parameters
    ----------
    paradigm : {"seed000", "seed001"}
    size : {"small", "paper"}
        The session it expects (bounds how long it plays if nobody says complete).
    n_trials : int, optional
        Online trials it expects (default: the size's).
    rng_seed : int
    speed : float
        Times real time (1: a live session; more for tests and demonstrations).
    prefix : str
        Stream-name prefix.
    listen_suffix : str
        The session's output streams' suffix (a replay's ``-replay``).
    chunk : int, optional
        Samples a push (default: one real-time sample period of wall time,
        ``max(1, speed)``, at most 1024: one sample a push at real time, as a low-latency
        amplifier, and as many pushes a second at any speed). The latency benchmark
        asks for a millisecond of wall time's samples (10 at 200 Hz and x50).
    """

    def __init__(self, paradigm: str, *, size: str = "small", n_trials: int | None = None,
                 rng_seed: int = 0, speed: float = 1.0, prefix: str = VIRTUAL_LAB,
                 listen_suffix: str = "", chunk: int | None = None) -> None:
        self.paradigm = check_option("paradigm", paradigm, PARADIGMS)
        check_option("size", size, SIZES)
        calibration, online = TRIALS[paradigm][size]
        self.expected = calibration + (online if n_trials is None else
                                       check_int("n_trials", n_trials, min_value=1))
        self.rng_seed = int(rng_seed)
        self.speed = check_float("speed", speed, min_value=0.01, max_value=10_000.0)
        self.prefix = prefix
        self.listen_suffix = listen_suffix
        self.stop_event = threading.Event()
        self.served = 0
        self._rng = keyed_generator(self.rng_seed, 11, 0)
        if paradigm == "seed000":
            panel = make_panel(Seed000Config.preset("small"), self.rng_seed)
            self.expert, self.brain = panel.experts[0], panel.brains[0]
            self.channels = list(SEED000_CHANNELS)
            self.sfreq_hz = DEFAULT_PARAMS.sfreq_hz
            self.box = None
        else:
            spec = SIM_PARTICIPANTS["P1"]
            person = draw_subject_seed001(keyed_generator(self.rng_seed, 11, 1),
                                          dataclasses.replace(SEED001_DEFAULT,
                                                              snr=float(spec["snr"])))
            session = draw_session(keyed_generator(self.rng_seed, 11, 2), person)
            self.observer = Seed001Observer(keyed_generator(self.rng_seed, 11, 3), session)
            self.chosen = int(spec["chosen_basket"]) - 1
            self.channels = list(SEED001_CHANNELS)
            self.sfreq_hz = float(session.sfreq_hz)
            self._announced = False
        # samples a push: one a sample period of wall time, as a low-latency amplifier
        default_chunk = min(1024, max(1, round(self.speed)))
        self.chunk = check_int("chunk", chunk if chunk is not None else default_chunk,
                               min_value=1, max_value=1024)

    # --------------------------------------------------------------- streams
    def _open(self) -> None:
        from mne_lsl.lsl import StreamInfo, StreamOutlet, local_clock

        origin = local_clock()
        self.clock = StreamClock(self.speed, origin, origin)
        self._wall0 = time.monotonic()
        eeg = StreamInfo(f"{self.prefix}-eeg", "EEG", len(self.channels), self.sfreq_hz,
                         "float32", f"{self.prefix}-eeg")
        eeg.set_channel_names(self.channels)
        eeg.set_channel_types("eeg")
        eeg.set_channel_units("volts")
        timing_description(eeg, self.clock)
        self._eeg = StreamOutlet(eeg, chunk_size=self.chunk)
        # every stream declares the clock its stamps are on (a recording maps each by it)
        markers = StreamInfo(f"{self.prefix}-markers", "Markers", 1, 0.0, "string",
                             f"{self.prefix}-markers")
        timing_description(markers, self.clock)
        self._markers = StreamOutlet(markers)
        self._tracker = None
        if self.paradigm == "seed000":
            tracker = StreamInfo(f"{self.prefix}-tracker", "MoCap", THROW_CHANNELS, 0.0,
                                 "float64", f"{self.prefix}-tracker")
            timing_description(tracker, self.clock)
            self._tracker = StreamOutlet(tracker)
        outs = output_streams(self.listen_suffix)
        listen = ["decisions", "cues" if self.paradigm == "seed000" else "robot"]
        self._inputs = {}
        for role in listen:
            inlet = PinnedInlet(role, StreamSpec(outs[role], "Markers", outs[role]))
            inlet.connect_in_background()
            self._inputs[role] = inlet
        self._next = 0  # index of the next EEG sample to push
        self._busy_until = 0  # the screen shows a movement (a throw) until this sample
        self._throwing = False  # a throw is being simulated
        self._future = np.zeros((len(self.channels), 0))  # generated, not yet pushed
        self._events: list[tuple[int, str, Any]] = []  # (sample index, kind, value)
        self._rest_blocks: queue.Queue = queue.Queue(maxsize=8)
        self._requests: queue.Queue = queue.Queue()
        self._made: queue.Queue = queue.Queue()
        self._generator = threading.Thread(target=self._generate, name="lab-generator",
                                           daemon=True)
        self._generator.start()

    def _generate(self) -> None:
        """Simulate off the push loop: rest blocks ahead of time, trials when asked."""
        while not self.stop_event.is_set():
            try:
                job = self._requests.get_nowait()
            except queue.Empty:
                job = None
            if job is not None:
                self._made.put((job[0], job[1](*job[2:])))
                continue
            try:
                self._rest_blocks.put(self._rest(), timeout=0.05)
            except queue.Full:
                pass

    def _close(self) -> None:
        self.stop_event.set()
        for inlet in self._inputs.values():
            inlet.close()
        self._eeg = self._markers = self._tracker = None

    def _stamp(self, index: int) -> float:
        return self.clock.origin_stream_s + index / self.sfreq_hz

    def _index(self, stamp: float) -> int:
        return int(np.ceil((stamp - self.clock.origin_stream_s) * self.sfreq_hz - 1e-6))

    # ------------------------------------------------------------ generating
    def _rest(self) -> np.ndarray:
        """Background EEG (no task signal), some seconds of it."""
        if self.paradigm == "seed000":
            trial = simulate_trials(np.zeros(1, bool), np.zeros(1, bool), self._rng, self.brain)
            return trial[0]
        x = self.observer.movement(self._rng, None, 2)
        return x[:, : int(round((self.observer.stimulus_s - 0.2) * self.sfreq_hz))]

    def _ensure(self, n: int) -> None:
        while self._future.shape[1] < n:
            try:
                block = self._rest_blocks.get(timeout=1.0)
            except queue.Empty:  # the generator fell behind: simulate here
                block = self._rest()
            self._future = np.concatenate([self._future, block], axis=1)

    def _splice(self, start: int, x: np.ndarray) -> None:
        """Put ``x`` into the stream from sample ``start`` (not yet pushed) on."""
        offset = start - self._next
        self._ensure(offset)
        self._future = np.concatenate([self._future[:, :offset], x], axis=1)

    def _schedule(self, index: int, kind: str, value: Any) -> None:
        self._events.append((index, kind, value))
        self._events.sort(key=lambda e: e[0])

    # --------------------------------------------------------------- seed 000
    def _on_cue(self, text: str, stamp: float) -> None:
        head = text.split("/")[0]
        if head == "state":
            state = int(text.split("/")[1])
            self.box = session_configuration(keyed_generator(self.rng_seed, 12, self.served),
                                             state, 1)
            b = self.box
            self._schedule(self._next, "marker", f"state/{state}/{float(b.distance_m[0]):.4f}/"
                           f"{float(b.tilt_rad[0]):.5f}/{float(b.pan_rad[0]):.5f}")
        elif head == "fixation" and self.box is not None:
            if self._throwing or self._next < self._busy_until:
                # a cue sent again while the expert still throws: one throw at a time
                logger.info("fixation cue during a throw: ignored")
                return
            self._throwing = True
            self._requests.put(("throw", self._simulate_throw, self.box, self.served,
                                self._index(stamp)))
            self.served += 1
        elif head == "complete":
            self.stop_event.set()

    def _simulate_throw(self, box, served: int, cue_index: int):
        rng = keyed_generator(self.rng_seed, 13, served)
        throw = self.expert.throw(box, rng)
        return simulated_recordings(throw, box, self.brain, rng)[0], throw, cue_index

    def _throw(self, made) -> None:
        rec, throw, cue_index = made
        start = max(cue_index, self._next + 1)
        self._splice(start, rec.eeg_v)
        fs = self.sfreq_hz
        ev = rec.events
        release = start + int(round(ev.release_s * fs))
        self._schedule(start, "marker", "fixation")
        self._schedule(start + int(round(ev.mpe_onset_s * fs)), "marker", "go")
        self._schedule(release, "tracker", throw_vector(rec.action_vector, rec.throw))
        self._schedule(release, "marker", "release")
        self._schedule(release, "marker", f"outcome/{'hit' if rec.success else 'miss'}")
        self._throwing = False
        self._busy_until = release + int(round(0.8 * fs))  # the ErrP's wait after it

    # --------------------------------------------------------------- seed 001
    def _on_robot(self, text: str, stamp: float) -> None:
        try:
            command = json.loads(text)
        except ValueError:
            return
        if "move" in command:
            online = command.get("phase") == "online"
            if online and not self._announced:
                self._schedule(self._next, "marker", f"chosen/{self.chosen}")
                self._announced = True
            judged = self.chosen if online else 2
            basket = int(command["move"])
            self._requests.put(("move", self._simulate_move, basket, judged, self.served,
                                command.get("trial")))
            self.served += 1
        elif "halt" in command:
            self._events = [e for e in self._events if not str(e[2]).startswith("move/")]

    def _simulate_move(self, basket: int, judged: int, served: int, trial):
        return basket, self.observer.movement(keyed_generator(self.rng_seed, 13, served),
                                              basket, judged), trial

    def _move(self, made) -> None:
        basket, x, trial = made
        start = max(self._next + int(round(_SHOW_DELAY_S * self.sfreq_hz)), self._busy_until)
        self._splice(start, x)
        self._busy_until = start + x.shape[1]  # one movement at a time on the screen
        onset = start + int(round(self.observer.stimulus_s * self.sfreq_hz))
        self._schedule(onset, "marker", f"move/{basket}" + ("" if trial is None
                                                             else f"/{int(trial)}"))

    # ----------------------------------------------------------------- loop
    def _push_due(self) -> None:
        due = int(self.speed * (time.monotonic() - self._wall0) * self.sfreq_hz) + 1
        while self._next + self.chunk <= due:
            self._push_chunk()

    def _push_chunk(self) -> None:
        """Push the next chunk of EEG, and the markers and tracker samples it reaches."""
        n = self.chunk
        self._ensure(n)
        x, self._future = self._future[:, :n], self._future[:, n:]
        stamps = self._stamp(self._next) + np.arange(n) / self.sfreq_hz
        self._eeg.push_chunk(np.ascontiguousarray(x.T, dtype=np.float32),
                             timestamp=stamps)
        self._next += n
        while self._events and self._events[0][0] < self._next:
            index, kind, value = self._events.pop(0)
            if kind == "marker":
                self._markers.push_sample([value], timestamp=self._stamp(index))
            else:
                self._tracker.push_sample(value, timestamp=self._stamp(index))

    def _next_push_wall(self) -> float:
        """``time.monotonic()`` at which the next chunk's last sample is due."""
        return self._wall0 + (self._next + self.chunk - 1) / (self.speed * self.sfreq_hz)

    def _sleep_s(self) -> float:
        """How long the loop sleeps: until the next push is due (a chunk goes out as its
        last sample's time comes, as an amplifier's), at most a millisecond (the lab's
        inputs are read between pushes)."""
        return min(0.001, max(0.0, self._next_push_wall() - time.monotonic()))

    def run(self, max_wall_s: float | None = None) -> dict[str, Any]:
        """Play until the session says complete (or :attr:`stop_event`, or ``max_wall_s``).

        Returns what was served: ``trials``, ``stream_s`` and ``speed``.
        """
        self._open()
        start = time.monotonic()
        limit = max_wall_s if max_wall_s is not None else None
        try:
            while not self.stop_event.is_set():
                self._push_due()
                for role, inlet in self._inputs.items():
                    texts, stamps = inlet.pull()
                    for text, stamp in zip(texts, stamps, strict=True):
                        if role == "decisions":
                            if text.startswith("{") and json.loads(text).get("event") \
                                    == "complete":
                                self.stop_event.set()
                        elif role == "cues":
                            self._on_cue(text, float(stamp))
                        else:
                            self._on_robot(text, float(stamp))
                while not self._made.empty():
                    kind, made = self._made.get_nowait()
                    (self._throw if kind == "throw" else self._move)(made)
                if limit is not None and time.monotonic() - start > limit:
                    break
                if self.served > 3 * self.expected + 50:
                    logger.warning("served %d trials, more than the session expects; "
                                   "stopping", self.served)
                    break
                time.sleep(self._sleep_s())
        finally:
            stream_s = self._next / self.sfreq_hz
            self._close()
        return {"trials": self.served, "stream_s": stream_s, "speed": self.speed}
