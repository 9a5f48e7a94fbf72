"""The virtual lab's pushes: their size and their moment, without LSL or a clock."""

from __future__ import annotations

import types

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.experiments.live import virtual_lab
from neurocoach.experiments.live.common import StreamClock
from neurocoach.experiments.live.virtual_lab import VirtualLab


@pytest.mark.parametrize("paradigm, speed, chunk", [
    ("seed000", 1.0, 1), ("seed000", 50.0, 50), ("seed001", 1.0, 1), ("seed001", 4.0, 4),
    ("seed000", 0.5, 1), ("seed000", 10_000.0, 1024),
])
def test_a_push_holds_a_real_time_sample_period_of_wall_time(paradigm, speed, chunk):
    assert VirtualLab(paradigm, speed=speed).chunk == chunk
    assert VirtualLab(paradigm, speed=speed, chunk=3).chunk == 3
    with pytest.raises(InputError, match="chunk"):
        VirtualLab(paradigm, speed=speed, chunk=0)


class _Outlet:
    def __init__(self) -> None:
        self.pushes: list[tuple[int, np.ndarray]] = []

    def push_chunk(self, x, timestamp) -> None:
        self.pushes.append((x.shape[0], np.asarray(timestamp)))


def test_a_chunk_goes_out_when_its_last_sample_is_due(monkeypatch):
    lab = VirtualLab("seed000", speed=50.0, chunk=10)  # the benchmark's millisecond
    now = [100.0]
    monkeypatch.setattr(virtual_lab, "time", types.SimpleNamespace(monotonic=lambda: now[0]))
    lab._wall0, lab._next, lab._events = 100.0, 0, []
    lab.clock = StreamClock(50.0, 0.0, 0.0)
    lab._future = np.zeros((len(lab.channels), 1000))
    lab._eeg = outlet = _Outlet()
    period_s = 1.0 / (50.0 * lab.sfreq_hz)  # wall time between samples
    for k in range(3):
        due = lab._next_push_wall()
        assert due == pytest.approx(100.0 + ((k + 1) * lab.chunk - 1) * period_s)
        now[0] = due - 0.1 * period_s
        assert lab._sleep_s() == pytest.approx(0.1 * period_s)  # it wakes when it is due
        lab._push_due()
        assert len(outlet.pushes) == k  # not yet: its last sample's time has not come
        now[0] = due - 1.0
        assert lab._sleep_s() == 0.001  # far ahead: it still reads its inputs each ms
        now[0] = due + 0.01 * period_s
        assert lab._sleep_s() == 0.0  # due: no sleep
        lab._push_due()
        assert len(outlet.pushes) == k + 1
        n, stamps = outlet.pushes[-1]
        assert n == lab.chunk
        np.testing.assert_allclose(np.diff(stamps), 1.0 / lab.sfreq_hz)  # stream time
