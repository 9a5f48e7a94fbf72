"""Input streams pinned by source id that survive a source that drops and comes back.

:class:`PinnedInlet` finds one Lab Streaming Layer stream by its ``source_id`` (and
host, when the lab's config names one; never by name alone, since LSL has no
authentication), opens an inlet with liblsl's clock synchronisation, and pulls whatever
has arrived without blocking. Twice a second it reads liblsl's clock offset for the
source (kept by :class:`~neurocoach.bci.live.clock.ClockMonitor`); liblsl raises there
when the source is gone, and the stream is then *lost*: a watch thread looks for it
again by its source id and opens it. liblsl does not always tell an inlet that its
outlet went away (while the sending program runs on, its clock service answers, and
the dead connection may simply stay silent), so the same thread also asks, twice a
second, which stream now holds the source id: a newer one (a restarted outlet, a new
uid) replaces the one held, as a loss and a recovery. Only the loop's thread touches
an open inlet. The transport is mne-lsl's bundled liblsl (:mod:`mne_lsl.lsl`); what is written
here is the pinning, the loss detection and the recovery.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass

import numpy as np

from neurocoach._validate import InputError
from neurocoach.bci.live.clock import ClockMonitor, ClockReport
from neurocoach.bci.live.config import StreamSpec

__all__ = ["PinnedInlet", "StreamEvent", "find_stream"]

logger = logging.getLogger(__name__)

_CLOCK_PERIOD_S = 0.5
_SEARCH_PERIOD_S = 0.2
_WATCH_PERIOD_S = 0.25  # how often a connected stream's source id is looked up again
_FIRST_OFFSET_TIMEOUT_S = 3.0
_MAX_CHUNK = 4096


@dataclass(frozen=True)
class StreamEvent:
    """Something that happened to a stream: ``kind`` is ``"connected"``, ``"lost"``,
    ``"recovered"`` or ``"refused"``; ``local_time_s`` is when, on the local LSL clock;
    ``detail`` says what (for a recovery, the new uid)."""

    stream: str
    kind: str
    local_time_s: float
    detail: str


def find_stream(spec: StreamSpec, timeout_s: float):
    """The one stream matching ``spec``, or None when none answers within ``timeout_s``.

    Raises
    ------
    InputError
        Streams with this source id on several hosts and no host pinned (anyone on the
        network may publish one), or a matching stream of another type.
    """
    from mne_lsl.lsl import resolve_streams

    found = resolve_streams(timeout=timeout_s, source_id=spec.source_id)
    found = [s for s in found if spec.host is None or s.hostname == spec.host]
    if not found:
        return None
    hosts = sorted({s.hostname for s in found})
    if len(hosts) > 1:
        raise InputError(f"streams: {len(found)} streams claim source_id {spec.source_id!r} "
                         f"from hosts {hosts}; pin the host in the lab config (LSL has no "
                         "authentication).")
    best = max(found, key=lambda s: s.created_at)  # a restarted outlet is the newest
    if best.stype != spec.type:
        raise InputError(f"streams: source_id {spec.source_id!r} is a {best.stype!r} stream; "
                         f"the config expects {spec.type!r}.")
    return best


def _open_inlet(info, timeout_s: float):
    """An open inlet on ``info`` with its first clock offset measured (which blocks)."""
    from mne_lsl.lsl import StreamInlet

    inlet = StreamInlet(info, recover=False, processing_flags=("clocksync",),
                        max_buffered=120)
    inlet.open_stream(timeout=timeout_s)
    offset = inlet.time_correction(timeout=_FIRST_OFFSET_TIMEOUT_S)
    return inlet, offset


class PinnedInlet:
    """One input stream, pinned by source id, with its clock and its losses watched.

    Parameters
    ----------
    role : str
        What the stream is in the session (``"eeg"``, ``"markers"``, ``"tracker"``).
    spec : StreamSpec
    timeout_s : float
        How long :meth:`connect` waits for the stream to appear.

    Attributes
    ----------
    info : mne_lsl.lsl.StreamInfo or None
        The connected stream's full description (channels, its ``desc``).
    lost : bool
        The source stopped answering and has not come back yet.
    """

    def __init__(self, role: str, spec: StreamSpec, timeout_s: float = 30.0) -> None:
        self.role = role
        self.spec = spec
        self.timeout_s = timeout_s
        self.info = None
        self.lost = False
        self.clock = ClockMonitor()
        self._inlet = None
        self._ready = None  # (inlet, offset) opened by the watch thread
        self._events: list[StreamEvent] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._wake = threading.Event()  # the loop found the stream lost: search now
        self._watch: threading.Thread | None = None
        self._next_clock = 0.0
        self._connected_once = False
        self._refusal = ""

    # -------------------------------------------------------------- connecting
    def connect(self) -> None:
        """Find the stream and open it; raises :class:`InputError` if it never answers."""
        info = find_stream(self.spec, self.timeout_s)
        if info is None:
            raise InputError(
                f"no LSL stream with source_id {self.spec.source_id!r} "
                f"({self.spec.name}, {self.spec.type}"
                f"{'' if self.spec.host is None else ', host ' + self.spec.host}) within "
                f"{self.timeout_s:g} s; start the {self.role} stream (or "
                "'neurocoach live virtual-lab') first.")
        try:
            inlet, offset = _open_inlet(info, max(self.timeout_s, 1.0))
        except Exception as err:  # noqa: BLE001 (it went again before it opened)
            raise InputError(f"the {self.role} stream {self.spec.source_id!r} went away while "
                             f"opening ({type(err).__name__}); start it again.") from None
        self._use(inlet, offset)
        self._connected_once = True
        self._start_watch()

    def connect_in_background(self) -> None:
        """Look for the stream in a thread until it appears, then open it.

        :meth:`pull` returns nothing until then: for a peer that may start after us (the
        virtual lab listening to the session's cues).
        """
        self.lost = True
        self._start_watch()

    def _use(self, inlet, offset: float) -> None:
        from mne_lsl.lsl import local_clock

        self._inlet = inlet
        self.info = inlet.get_sinfo()
        self.clock.add(local_clock(), offset)
        self._next_clock = time.monotonic() + _CLOCK_PERIOD_S

    def _start_watch(self) -> None:
        if self._watch is None:
            self._watch = threading.Thread(target=self._watch_source, name=f"watch-{self.role}",
                                           daemon=True)
            self._watch.start()

    def _watch_source(self) -> None:
        """Open the stream again when it is lost, or when a newer one holds its source id."""
        while not self._stop.is_set():
            with self._lock:
                waiting = self._ready is not None  # the loop has not taken the last one
            if waiting or not self.lost:
                self._wake.wait(0.05 if waiting else _WATCH_PERIOD_S)
                self._wake.clear()
                if self._stop.is_set() or waiting:
                    continue
            held = None if self.lost else self.info
            try:
                info = find_stream(self.spec, _SEARCH_PERIOD_S)
            except InputError as err:
                if str(err) != self._refusal:  # once per distinct refusal
                    self._refusal = str(err)
                    self._event("refused", str(err))
                self._stop.wait(1.0)
                continue
            if info is None or (held is not None and info.uid == held.uid):
                continue
            try:
                inlet, offset = _open_inlet(info, 2.0)
            except Exception:  # noqa: BLE001 (gone again: keep looking)
                continue
            with self._lock:
                self._ready = (inlet, offset)

    def close(self) -> None:
        """Stop watching and close the inlet."""
        self._stop.set()
        self._wake.set()
        if self._watch is not None:
            self._watch.join(timeout=2.0)
        with self._lock:
            ready, self._ready = self._ready, None
        for inlet in (self._inlet, None if ready is None else ready[0]):
            if inlet is not None:
                try:
                    inlet.close_stream()
                except Exception:  # noqa: BLE001 (closing a lost stream may fail)
                    pass
        self._inlet = None

    # ------------------------------------------------------------------ events
    def _event(self, kind: str, detail: str) -> None:
        from mne_lsl.lsl import local_clock

        with self._lock:
            self._events.append(StreamEvent(self.role, kind, local_clock(), detail))
        if kind in ("lost", "refused"):
            logger.warning("%s stream %s: %s", self.role, kind, detail)

    def events(self) -> list[StreamEvent]:
        """What happened to the stream since the last call."""
        with self._lock:
            out, self._events = self._events, []
        return out

    def clock_report(self) -> ClockReport:
        """The source's clock as measured so far."""
        return self.clock.report()

    def flush(self) -> None:
        """Drop what has arrived and not been pulled."""
        if self._inlet is not None:
            try:
                self._inlet.flush()
            except Exception as err:  # noqa: BLE001 (lost meanwhile)
                self._lose(f"flush failed ({type(err).__name__})")

    def _lose(self, detail: str) -> None:
        if not self.lost:
            self.lost = True
            self._event("lost", detail)
            self._drop_inlet()
            self._wake.set()

    def _drop_inlet(self) -> None:
        old, self._inlet = self._inlet, None
        if old is not None:
            try:
                old.close_stream()
            except Exception:  # noqa: BLE001 (closing a lost stream may fail)
                pass

    # ------------------------------------------------------------------ pulling
    def pull(self) -> tuple[np.ndarray | list, np.ndarray]:
        """Everything that arrived since the last pull: ``(samples, stamps)``.

        Numeric streams give ``(n, n_channels)`` arrays, string streams a list of
        strings (the first channel of each sample); stamps are on the local LSL clock.
        Never blocks; returns nothing while the stream is lost, and takes the stream
        back once the search thread has opened it again.
        """
        from mne_lsl.lsl import local_clock

        with self._lock:
            ready, self._ready = self._ready, None
        if ready is not None:
            if not self.lost:  # held a stream that a newer one with its source id replaces
                self._event("lost", f"the source restarted (uid {self.info.uid} replaced)")
                self._drop_inlet()
            inlet, offset = ready
            self._use(inlet, offset)
            self.lost = False
            self._event("recovered" if self._connected_once else "connected",
                        f"uid {self.info.uid}")
            self._connected_once = True
        if self._inlet is None:
            return self._empty()
        if time.monotonic() >= self._next_clock:
            self._next_clock = time.monotonic() + _CLOCK_PERIOD_S
            try:
                self.clock.add(local_clock(), self._inlet.time_correction(timeout=0.0))
            except Exception as err:  # noqa: BLE001 (liblsl's LostError, a timeout)
                self._lose(f"no clock offset from the source ({type(err).__name__})")
                return self._empty()
        if self.is_string:
            return self._pull_strings()
        chunks, stamps = [], []
        while True:
            try:
                data, ts = self._inlet.pull_chunk(timeout=0.0, max_samples=_MAX_CHUNK)
            except Exception as err:  # noqa: BLE001 (liblsl's LostError and its kin)
                self._lose(f"pull failed ({type(err).__name__})")
                break
            if len(ts) == 0:
                break
            # copies, at once: mne-lsl returns views of buffers its next pull overwrites
            chunks.append(np.array(data, dtype=np.float64))
            stamps.append(np.array(ts, dtype=np.float64))
            if len(ts) < _MAX_CHUNK:
                break
        if not stamps:
            return self._empty()
        if len(chunks) == 1:
            return chunks[0], stamps[0]
        return np.concatenate(chunks), np.concatenate(stamps)

    def _pull_strings(self) -> tuple[list[str], np.ndarray]:
        # one sample at a time: mne-lsl's pull_chunk walks its whole string buffer in
        # Python on every call (about 10 ms at 4096 samples), pull_sample one pointer
        texts, stamps = [], []
        while len(texts) < _MAX_CHUNK:
            try:
                sample, stamp = self._inlet.pull_sample(timeout=0.0)
            except Exception as err:  # noqa: BLE001 (liblsl's LostError and its kin)
                self._lose(f"pull failed ({type(err).__name__})")
                break
            if stamp is None:
                break
            texts.append(str(sample[0]))
            stamps.append(float(stamp))
        return texts, np.asarray(stamps, np.float64)

    @property
    def is_string(self) -> bool:
        """A stream of strings (markers), not of numbers."""
        return self.info is not None and self.info.dtype == "string" or (
            self.info is None and self.spec.type == "Markers")

    def _empty(self):
        if self.is_string:
            return [], np.empty(0)
        n = 0 if self.info is None else self.info.n_channels
        return np.empty((0, n)), np.empty(0)
