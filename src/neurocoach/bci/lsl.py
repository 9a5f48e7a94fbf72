"""Trials over Lab Streaming Layer: a live source with the simulated session's interface.

An online set-up streams three things on the lab network: the amplifier's EEG, the
experiment's event markers, and the motion tracker's measurement of each throw (seed
000 used a Kinect). :class:`LSLTrialSource` listens to those three streams and yields
the same :class:`~neurocoach.bci.source.TrialRecording` objects that
:class:`~neurocoach.bci.source.SimulatedSession` yields, so the teaching loop and the
decoders run unchanged on a live person; it cannot know the truth, so ``success`` and
``miss_radial_m`` are None. :class:`LSLSessionPlayer` is the other side: it plays
recorded or simulated trials as those three streams, so that the whole path can be
tested without an amplifier (and so that a lab can check its own LSL tools against
known data).

Streams (``name`` is a prefix, default ``"neurocoach"``):

=====================  ===========  =========================================================
name                   type         content
=====================  ===========  =========================================================
``<name>-eeg``         ``EEG``      float32 volts, the recording's channels and rate
``<name>-markers``     ``Markers``  one string per event: ``fixation``, ``mpe``, ``release``,
                                    ``flight_end``, ``decision``
``<name>-throw``       ``MoCap``    one float64 sample per throw at release: the 18-number
                                    junction action, joint angles (5), joint velocities
                                    (5), release position (3) and velocity (3)
=====================  ===========  =========================================================

All three use the LSL clock of the sending machine; a trial is cut from the EEG
samples whose time stamps lie in ``[fixation, decision)``. The LSL transport is
mne-lsl's bundled liblsl (:mod:`mne_lsl.lsl`); what is written here is only the
assembly of trials from the three streams.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Iterator, Sequence

import numpy as np

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.bci.protocol import TrialEvents
from neurocoach.bci.source import TrialRecording
from neurocoach.people.throw_parameters import ThrowParameters

__all__ = ["MARKERS", "THROW_CHANNELS", "LSLSessionPlayer", "LSLTrialSource", "throw_from_vector",
           "throw_vector"]

logger = logging.getLogger(__name__)

MARKERS: tuple[str, ...] = ("fixation", "mpe", "release", "flight_end", "decision")
"""The marker strings of one trial, in order (the fields of :class:`TrialEvents`)."""
_FIELDS = ("fixation_s", "mpe_onset_s", "release_s", "flight_end_s", "decision_s")
_N_JOINTS = 5
THROW_CHANNELS: int = 18 + 2 * _N_JOINTS + 6
"""Numbers per throw sample: action (18), q (5), qdot (5), release position and
velocity (3 + 3)."""


def throw_vector(action_vector: np.ndarray, throw: ThrowParameters) -> np.ndarray:
    """One tracker sample (:data:`THROW_CHANNELS` numbers) of a throw at release."""
    t = throw
    return np.concatenate([action_vector, t.q, t.qdot, t.release_position_m,
                           t.release_velocity_mps]).astype(np.float64)


def throw_from_vector(v: np.ndarray) -> tuple[np.ndarray, ThrowParameters]:
    """The action vector (18,) and the throw of one tracker sample."""
    j = _N_JOINTS
    return v[:18].copy(), ThrowParameters(v[18:18 + j].copy(), v[18 + j:18 + 2 * j].copy(),
                                          v[18 + 2 * j:21 + 2 * j].copy(), v[21 + 2 * j:].copy())


class LSLSessionPlayer:
    """Play trial recordings as an amplifier, a marker source and a tracker would.

    Parameters
    ----------
    channel_names : sequence of str
        EEG channel names (the recordings' row order).
    sfreq_hz : float
        EEG rate.
    name : str
        Stream-name prefix.

    Notes
    -----
    The outlets exist from construction until :meth:`close`; use the player as a
    context manager. Time stamps are set explicitly from the recordings' own sample
    times, so :meth:`play` may push faster than real time (``realtime=False``) and the
    listener still sees the trial's true timing.
    """

    def __init__(self, channel_names: Sequence[str], sfreq_hz: float,
                 name: str = "neurocoach") -> None:
        from mne_lsl.lsl import StreamInfo, StreamOutlet

        self.sfreq_hz = check_float("sfreq_hz", sfreq_hz, min_value=0.0, min_inclusive=False)
        self.channel_names = list(channel_names)
        if not self.channel_names:
            raise InputError("channel_names is empty; name the EEG channels.")
        eeg = StreamInfo(f"{name}-eeg", "EEG", len(self.channel_names), self.sfreq_hz,
                         "float32", f"{name}-eeg")
        eeg.set_channel_names(self.channel_names)
        eeg.set_channel_types("eeg")
        eeg.set_channel_units("volts")
        markers = StreamInfo(f"{name}-markers", "Markers", 1, 0.0, "string",
                             f"{name}-markers")
        throws = StreamInfo(f"{name}-throw", "MoCap", THROW_CHANNELS, 0.0, "float64",
                            f"{name}-throw")
        self._eeg = StreamOutlet(eeg)
        self._markers = StreamOutlet(markers)
        self._throws = StreamOutlet(throws)

    def __enter__(self) -> LSLSessionPlayer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Destroy the outlets (listeners see the streams end)."""
        self._eeg = self._markers = self._throws = None

    def wait_for_listener(self, timeout_s: float = 10.0) -> bool:
        """Wait until something listens to all three streams; True if it does."""
        return all(o.wait_for_consumers(timeout_s)
                   for o in (self._eeg, self._markers, self._throws))

    def play(self, recordings: Iterable[TrialRecording], *, realtime: bool = False,
             gap_s: float = 0.5) -> int:
        """Stream trials one after another; returns how many were played.

        Parameters
        ----------
        recordings : iterable of TrialRecording
            EEG ``(n_channels, n_samples)`` at :attr:`sfreq_hz` with the player's
            channel count.
        realtime : bool
            Pace the pushes to the wall clock (a live session); False pushes as fast as
            the network takes them, with the same time stamps.
        gap_s : float
            Pause between trials on the streams' clock, s.
        """
        from mne_lsl.lsl import local_clock

        if self._eeg is None:
            raise InputError("the player is closed; make a new LSLSessionPlayer.")
        start = local_clock()
        clock_s = start
        n = 0
        for rec in recordings:
            x = np.asarray(rec.eeg_v, dtype=np.float32)
            if x.ndim != 2 or x.shape[0] != len(self.channel_names):
                raise InputError(f"trial {n}: EEG of shape {x.shape}; the player streams "
                                 f"{len(self.channel_names)} channels.")
            if abs(rec.sfreq_hz - self.sfreq_hz) > 1e-9:
                raise InputError(f"trial {n}: {rec.sfreq_hz:g} Hz; the player streams "
                                 f"{self.sfreq_hz:g} Hz.")
            stamps = clock_s + np.arange(x.shape[1]) / self.sfreq_hz
            if realtime:
                time.sleep(max(0.0, stamps[-1] - local_clock()))
            self._eeg.push_chunk(np.ascontiguousarray(x.T), timestamp=stamps)
            for marker, field in zip(MARKERS, _FIELDS, strict=True):
                self._markers.push_sample([marker], timestamp=clock_s + getattr(rec.events,
                                                                                field))
            self._throws.push_sample(throw_vector(rec.action_vector, rec.throw),
                                     timestamp=clock_s + rec.events.release_s)
            clock_s = stamps[-1] + 1.0 / self.sfreq_hz + gap_s
            n += 1
        logger.info("played %d trials (%.1f s of stream time)", n, clock_s - start)
        return n


class LSLTrialSource:
    """Trial recordings assembled from live EEG, marker and throw streams.

    Parameters
    ----------
    name : str
        Stream-name prefix (streams ``<name>-eeg``, ``<name>-markers``,
        ``<name>-throw``).
    timeout_s : float
        How long to wait for the streams to appear, and for the next trial's data.

    Attributes
    ----------
    channel_names : list of str
    sfreq_hz : float
    """

    def __init__(self, name: str = "neurocoach", timeout_s: float = 10.0) -> None:
        from mne_lsl.lsl import StreamInlet, resolve_streams

        self.timeout_s = check_float("timeout_s", timeout_s, min_value=0.0,
                                     min_inclusive=False)
        self._inlets = {}
        for kind in ("eeg", "markers", "throw"):
            found = resolve_streams(timeout=self.timeout_s, name=f"{name}-{kind}")
            if not found:
                raise InputError(f"no LSL stream named {name}-{kind} within "
                                 f"{self.timeout_s:g} s; start the amplifier, marker and "
                                 "tracker streams (or an LSLSessionPlayer) first.")
            inlet = StreamInlet(found[0], processing_flags=("clocksync",))
            inlet.open_stream(timeout=self.timeout_s)
            self._inlets[kind] = inlet
        eeg = self._inlets["eeg"].get_sinfo()
        self.channel_names = eeg.get_channel_names() or [f"ch{i}" for i in
                                                         range(eeg.n_channels)]
        self.sfreq_hz = float(eeg.sfreq)
        if self.sfreq_hz <= 0:
            raise InputError(f"stream {name}-eeg has no nominal rate; an EEG stream needs one.")
        if self._inlets["throw"].n_channels != THROW_CHANNELS:
            raise InputError(f"stream {name}-throw has {self._inlets['throw'].n_channels} "
                             f"channels; expected {THROW_CHANNELS} (see THROW_CHANNELS).")
        self._eeg = np.empty((0, eeg.n_channels), np.float32)
        self._eeg_t = np.empty(0)
        self._markers: list[tuple[float, str]] = []
        self._throws: list[tuple[float, np.ndarray]] = []

    def close(self) -> None:
        """Close the three inlets."""
        for inlet in self._inlets.values():
            inlet.close_stream()

    def _pull(self) -> None:
        x, t = self._inlets["eeg"].pull_chunk(timeout=0.0)
        if len(t):
            self._eeg = np.concatenate([self._eeg, np.asarray(x, np.float32)])
            self._eeg_t = np.concatenate([self._eeg_t, t])
        m, t = self._inlets["markers"].pull_chunk(timeout=0.0)
        self._markers += [(float(ts), row[0]) for row, ts in zip(m, t, strict=True)]
        v, t = self._inlets["throw"].pull_chunk(timeout=0.0)
        self._throws += [(float(ts), np.asarray(row)) for row, ts in zip(v, t, strict=True)]

    def _next_trial(self) -> TrialRecording | None:
        names = [m for _, m in self._markers]
        if "fixation" not in names:
            return None
        i0 = names.index("fixation")
        if names[i0:i0 + len(MARKERS)] != list(MARKERS):
            if len(names) - i0 >= len(MARKERS):
                raise InputError(f"markers {names[i0:i0 + len(MARKERS)]} out of order; a "
                                 f"trial sends {list(MARKERS)}.")
            return None
        times = [t for t, _ in self._markers[i0:i0 + len(MARKERS)]]
        half = 0.5 / self.sfreq_hz  # each inlet's clock correction jitters a little
        last = times[-1] - 1.0 / self.sfreq_hz
        if not self._throws or self._eeg_t.size == 0 or self._eeg_t[-1] < last - half:
            return None  # the trial's EEG or its throw has not arrived yet
        keep = (self._eeg_t >= times[0] - half) & (self._eeg_t < times[-1] - half)
        eeg = self._eeg[keep].T.astype(np.float64)
        stamp, vector = self._throws.pop(0)
        self._markers = self._markers[i0 + len(MARKERS):]
        drop = self._eeg_t < times[-1] - half
        self._eeg, self._eeg_t = self._eeg[~drop], self._eeg_t[~drop]
        if not times[0] - half <= stamp <= times[-1] + half:
            raise InputError(f"the throw sample at {stamp:.3f} s falls outside its trial "
                             f"({times[0]:.3f}-{times[-1]:.3f} s); check the tracker's clock.")
        events = TrialEvents(*(t - times[0] for t in times))
        action, throw = throw_from_vector(vector)
        return TrialRecording(eeg_v=eeg, sfreq_hz=self.sfreq_hz, events=events, throw=throw,
                              action_vector=action, success=None, miss_radial_m=None)

    def recordings(self, n_trials: int) -> Iterator[TrialRecording]:
        """Yield the next ``n_trials`` trials as they complete on the streams.

        Raises :class:`~neurocoach._validate.InputError` when no trial completes within
        ``timeout_s``.
        """
        n_trials = check_int("n_trials", n_trials, min_value=1)
        done = 0
        waited_since = time.monotonic()
        while done < n_trials:
            self._pull()
            rec = self._next_trial()
            if rec is None:
                if time.monotonic() - waited_since > self.timeout_s:
                    raise InputError(f"no complete trial on the LSL streams for "
                                     f"{self.timeout_s:g} s (got {done} of {n_trials}).")
                time.sleep(0.01)
                continue
            done += 1
            waited_since = time.monotonic()
            yield rec
