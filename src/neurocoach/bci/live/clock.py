"""Clock offsets of a stream's source: drift (ppm) and offset uncertainty, with warnings.

LSL time-stamps every sample on the sending machine's clock; an inlet's
``time_correction()`` measures the offset to the receiving machine's clock (the
``clocksync`` processing flag applies it to the time stamps). :class:`ClockMonitor`
keeps those measurements, fits a line through them (the slope is the drift between the
two clocks, in parts per million) and takes the residuals' spread as the offset's
uncertainty; a drift beyond :data:`MAX_DRIFT_PPM` or an uncertainty beyond
:data:`MAX_UNCERTAINTY_S` is a warning the operator sees. Written by hand: a few lines
of least squares over liblsl's measurements.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

__all__ = ["MAX_DRIFT_PPM", "MAX_UNCERTAINTY_S", "ClockMonitor", "ClockReport"]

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
