"""The EEG as it arrives: a bounded buffer of samples that cuts windows by sample index.

Every sample gets a running index (0 for the first sample the loop received). A trial's
window is found from its markers' time stamps (:meth:`SampleBuffer.index_at`) and cut as
a fixed number of samples (:meth:`SampleBuffer.window`), so a window always has the
length its detector was fitted on and a replay at another speed cuts the same samples.
A window is refused, with the reason, when a time-stamp gap over 1.5 sample intervals
(samples the source dropped) or a NaN sample lies inside it, or when it is older than
the buffer keeps; it is ``None`` while its last sample has not arrived. Written by hand:
a ring buffer over numpy arrays.
"""

from __future__ import annotations

import numpy as np

from neurocoach._validate import InputError, check_float, check_int

__all__ = ["GAP_SAMPLES", "SampleBuffer", "WindowRefused"]

#: A step between time stamps beyond this many sample intervals is a gap.
GAP_SAMPLES = 1.5


class WindowRefused(Exception):
    """A trial's window cannot be decided on; ``str(err)`` is the reason."""


class SampleBuffer:
    """The last ``capacity_s`` seconds of a stream, indexed from its first sample.

    Parameters
    ----------
    n_channels : int
    interval_s : float
        The expected step between time stamps (1 / rate, divided by the source's speed
        for a virtual lab that plays faster than real time).
    capacity_s : float
        Seconds of samples kept (older ones are dropped; memory stays bounded).
    """

    def __init__(self, n_channels: int, interval_s: float, capacity_s: float = 120.0) -> None:
        self.n_channels = check_int("n_channels", n_channels, min_value=1)
        self.interval_s = check_float("interval_s", interval_s, min_value=0.0,
                                      min_inclusive=False)
        capacity = int(np.ceil(check_float("capacity_s", capacity_s, min_value=1.0)
                               / self.interval_s))
        self._data = np.zeros((capacity, self.n_channels), np.float64)
        self._stamps = np.zeros(capacity, np.float64)
        self._bad = np.zeros(capacity, bool)  # NaN or infinite sample
        self._gap = np.zeros(capacity, bool)  # a gap before this sample
        self._arrival = np.zeros(capacity, np.float64)  # local clock when it arrived
        self.capacity = capacity
        self.n_received = 0  # running index of the next sample
        self.n_gaps = 0
        self.n_bad = 0
        self.first_stamp: float | None = None  # of the first sample received
        self.last_stamp: float | None = None

    # ------------------------------------------------------------------ filling
    def extend(self, samples: np.ndarray, stamps: np.ndarray,
               arrival_s: float | None = None) -> None:
        """Append samples ``(n, n_channels)`` with their time stamps ``(n,)``.

        ``arrival_s`` is when they arrived, on the local clock (for the loop's own
        latency, :meth:`arrival`).
        """
        samples = np.asarray(samples, np.float64)
        stamps = np.asarray(stamps, np.float64)
        if samples.ndim != 2 or samples.shape[1] != self.n_channels:
            raise InputError(f"samples must have shape (n, {self.n_channels}); got "
                             f"{samples.shape}.")
        n = samples.shape[0]
        if n == 0:
            return
        if stamps.shape != (n,):
            raise InputError(f"stamps must have shape ({n},); got {stamps.shape}.")
        prev = self.last_stamp if self.last_stamp is not None else stamps[0] - self.interval_s
        steps = np.diff(np.concatenate([[prev], stamps]))
        gap = steps > GAP_SAMPLES * self.interval_s
        bad = ~np.isfinite(samples).all(axis=1)
        for start in range(0, n, self.capacity):  # a chunk longer than the ring
            stop = min(n, start + self.capacity)
            idx = (self.n_received + np.arange(stop - start)) % self.capacity
            self._data[idx] = samples[start:stop]
            self._stamps[idx] = stamps[start:stop]
            self._bad[idx] = bad[start:stop]
            self._gap[idx] = gap[start:stop]
            self._arrival[idx] = np.nan if arrival_s is None else arrival_s
            self.n_received += stop - start
        self.n_gaps += int(gap.sum())
        self.n_bad += int(bad.sum())
        if self.first_stamp is None:
            self.first_stamp = float(stamps[0])
        self.last_stamp = float(stamps[-1])

    # ------------------------------------------------------------------ reading
    @property
    def first_kept(self) -> int:
        """Running index of the oldest sample still kept."""
        return max(0, self.n_received - self.capacity)

    def _slots(self, start: int, stop: int) -> np.ndarray:
        return np.arange(start, stop) % self.capacity

    def index_at(self, time_s: float) -> int | None:
        """Running index of the kept sample nearest ``time_s`` (a tie: the later one).

        The first sample stamped at or after ``time_s`` minus half a sampling interval:
        an event stamped on a sample's time finds that sample whatever the few
        microseconds by which two inlets' clock corrections differ (at or after
        ``time_s`` exactly would move the window by a sample with them). None while no
        sample that late has arrived.
        """
        earliest = time_s - 0.5 * self.interval_s
        if self.n_received == 0 or self.last_stamp is None or self.last_stamp < earliest:
            return None
        # the kept stamps, oldest first, are at most two runs of the ring: searched in
        # place (a copy of the whole ring cost 0.3 ms a call at x50's 1.2 M samples)
        first, n_kept = self.first_kept, self.n_received - self.first_kept
        head = first % self.capacity
        older = self._stamps[head:min(self.capacity, head + n_kept)]
        if older[-1] >= earliest or len(older) == n_kept:
            return first + int(np.searchsorted(older, earliest))
        newer = self._stamps[:n_kept - len(older)]
        return first + len(older) + int(np.searchsorted(newer, earliest))

    def stamp(self, index: int) -> float:
        """Time stamp of the sample with running index ``index`` (it must be kept)."""
        if not self.first_kept <= index < self.n_received:
            raise WindowRefused(f"sample {index} is no longer kept")
        return float(self._stamps[index % self.capacity])

    def arrival(self, index: int) -> float:
        """When the sample with running index ``index`` arrived, local clock (NaN: not told)."""
        if not self.first_kept <= index < self.n_received:
            raise WindowRefused(f"sample {index} is no longer kept")
        return float(self._arrival[index % self.capacity])

    def window(self, start: int, n_samples: int) -> np.ndarray | None:
        """Samples ``[start, start + n_samples)`` as ``(n_channels, n_samples)``.

        Returns None while the last one has not arrived.

        Raises
        ------
        WindowRefused
            A gap or a non-finite sample inside the window, or a window older than the
            buffer keeps.
        """
        stop = start + n_samples
        if start < 0:
            raise WindowRefused("the window starts before the first sample received")
        if stop > self.n_received:
            return None
        if start < self.first_kept:
            raise WindowRefused("the window is older than the buffer keeps")
        slots = self._slots(start, stop)
        gaps = np.flatnonzero(self._gap[slots][1:])
        if gaps.size:
            lost = (self._stamps[slots][gaps[0] + 1] - self._stamps[slots][gaps[0]])
            raise WindowRefused(f"a {1e3 * lost:.0f} ms gap in the EEG time stamps inside "
                                "the window (samples dropped)")
        if self._bad[slots].any():
            raise WindowRefused(f"{int(self._bad[slots].sum())} NaN or infinite samples "
                                "inside the window")
        return self._data[slots].T.copy()

    def latest(self, n_samples: int) -> tuple[np.ndarray, np.ndarray]:
        """The last ``n_samples`` kept (fewer at the start): ``(n_channels, n)``, stamps."""
        n = min(n_samples, self.n_received - self.first_kept)
        slots = self._slots(self.n_received - n, self.n_received)
        return self._data[slots].T.copy(), self._stamps[slots].copy()
