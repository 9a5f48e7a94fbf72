"""Clock offsets of a stream's source: drift (ppm) and offset uncertainty, with warnings.

LSL time-stamps every sample on the sending machine's clock; an inlet's
``time_correction()`` measures the offset to the receiving machine's clock (the
``clocksync`` processing flag applies it to the time stamps). :class:`ClockMonitor`
keeps those measurements, fits a line through them (the slope is the drift between the
two clocks, in parts per million) and takes the residuals' spread as the offset's
uncertainty; a drift beyond :data:`MAX_DRIFT_PPM` or an uncertainty beyond
:data:`MAX_UNCERTAINTY_S` is a warning the operator sees. Written by hand: a few lines
of least squares over liblsl's measurements.

A virtual lab (or a replay) may play faster than real time. It says so in each of
its streams' descriptions (``<neurocoach><speed>``, ``<origin_stream_s>``,
``<origin_local_s>``): its time stamps run on a stream clock that advances ``speed``
times faster than the local clock from those origins. :class:`StreamClock` maps a
stream time stamp to the local clock, so a decision's latency is measured from the
moment its window's last sample was sent, at any speed; a real amplifier has no such
description and its stamps are the local clock itself (after LSL's clock correction).
:func:`timing_description` writes it, :meth:`StreamClock.from_info` reads it from a live
stream and :meth:`StreamClock.from_recorded` from a recorded one.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_DRIFT_PPM", "MAX_UNCERTAINTY_S", "ClockMonitor", "ClockReport", "StreamClock",
           "timing_description"]

#: A drift beyond this (parts per million) is reported.
MAX_DRIFT_PPM = 50.0
#: An offset uncertainty beyond this (seconds) is reported.
MAX_UNCERTAINTY_S = 0.002


@dataclass(frozen=True)
class ClockReport:
    """One source's clock, as measured so far.

    Attributes
    ----------
    offset_s : float or None
        The latest offset (receiver's clock minus the source's), s.
    drift_ppm : float or None
        Slope of the offsets against the receiver's clock, parts per million (None
        with fewer than 3 measurements or under 1 s of them).
    uncertainty_s : float or None
        Standard deviation of the offsets about the fitted line, s.
    n : int
        Measurements kept.
    """

    offset_s: float | None
    drift_ppm: float | None
    uncertainty_s: float | None
    n: int

    def warnings(self) -> list[str]:
        """What an operator should know: drift or uncertainty beyond the limits."""
        out = []
        if self.drift_ppm is not None and abs(self.drift_ppm) > MAX_DRIFT_PPM:
            out.append(f"clock drift {self.drift_ppm:+.0f} ppm (limit {MAX_DRIFT_PPM:g})")
        if self.uncertainty_s is not None and self.uncertainty_s > MAX_UNCERTAINTY_S:
            out.append(f"clock offset uncertainty {1e3 * self.uncertainty_s:.1f} ms "
                       f"(limit {1e3 * MAX_UNCERTAINTY_S:g} ms)")
        return out


class ClockMonitor:
    """Offsets measured over time, with their drift and spread.

    Parameters
    ----------
    maxlen : int
        Measurements kept (the oldest are dropped).
    """

    def __init__(self, maxlen: int = 120) -> None:
        self._t: deque[float] = deque(maxlen=maxlen)
        self._offset: deque[float] = deque(maxlen=maxlen)

    def add(self, local_time_s: float, offset_s: float) -> None:
        """Record an offset measured at ``local_time_s`` on the receiver's clock."""
        self._t.append(float(local_time_s))
        self._offset.append(float(offset_s))

    def report(self) -> ClockReport:
        """The clock as measured so far."""
        n = len(self._t)
        if n == 0:
            return ClockReport(None, None, None, 0)
        offset = self._offset[-1]
        t = np.asarray(self._t)
        if n < 3 or t[-1] - t[0] < 1.0:
            return ClockReport(offset, None, None, n)
        y = np.asarray(self._offset)
        slope, intercept = np.polyfit(t - t[0], y, 1)
        residual = y - (slope * (t - t[0]) + intercept)
        return ClockReport(offset, float(slope * 1e6), float(np.std(residual, ddof=2)), n)


@dataclass(frozen=True)
class StreamClock:
    """A source's time base: ``local = origin_local_s + (stamp - origin_stream_s) / speed``."""

    speed: float = 1.0
    origin_stream_s: float = 0.0
    origin_local_s: float = 0.0

    @classmethod
    def from_info(cls, info) -> StreamClock:
        """The time base an LSL stream's description declares (identity when none)."""
        try:
            node = info.desc.child("neurocoach")
            if node.empty():
                return cls()
            return cls(float(node.child_value("speed")),
                       float(node.child_value("origin_stream_s")),
                       float(node.child_value("origin_local_s")))
        except (ValueError, AttributeError):
            return cls()

    @classmethod
    def from_recorded(cls, stream: dict) -> StreamClock:
        """The time base a recorded stream declares (a :func:`pyxdf.load_xdf` stream;
        identity when none)."""
        try:
            node = stream["info"]["desc"][0]["neurocoach"][0]
            return cls(*(float(node[key][0])
                         for key in ("speed", "origin_stream_s", "origin_local_s")))
        except (KeyError, IndexError, TypeError, ValueError):
            return cls()

    @property
    def is_local(self) -> bool:
        """The stamps are the local clock itself (an amplifier's, or real time)."""
        return self.speed == 1.0 and self.origin_stream_s == self.origin_local_s

    def to_local(self, stamp_s: float) -> float:
        """The local-clock time of a stream time stamp."""
        return self.origin_local_s + (float(stamp_s) - self.origin_stream_s) / self.speed

    def to_stream(self, local_s: float) -> float:
        """The stream time stamp of a local-clock time."""
        return self.origin_stream_s + (float(local_s) - self.origin_local_s) * self.speed


def timing_description(info, clock: StreamClock) -> None:
    """Write ``clock`` into an outlet's stream description (before the outlet exists)."""
    node = info.desc.append_child("neurocoach")
    node.append_child_value("speed", repr(float(clock.speed)))
    node.append_child_value("origin_stream_s", repr(float(clock.origin_stream_s)))
    node.append_child_value("origin_local_s", repr(float(clock.origin_local_s)))
