"""Seed 000's warm-up decode: once per online trial, just before its window completes.

The paradigm runs against a stand-in for the session (a real EEG buffer, no streams):
the decoder's answer is never used, so what is checked is when it runs and that nothing
it does reaches the session; ``test_live_session.py`` checks the decisions end to end.
"""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np

from live_helpers import lab_config
from neurocoach.bci.live.buffer import SampleBuffer
from neurocoach.experiments.live import seed000 as live000

FS_HZ = 200.0


class CountingDecoder:
    """Records the shapes it is given; warns and raises when told to."""

    def __init__(self, fail: bool = False) -> None:
        self.calls: list[tuple[tuple[int, ...], tuple[int, ...]]] = []
        self.fail = fail

    def decode_windows(self, erd_x, errp_x):
        self.calls.append((erd_x.shape, errp_x.shape))
        if self.fail:
            np.log(-errp_x)  # a RuntimeWarning, as NaN or a negative would give
            warnings.warn("a decoder's own warning", UserWarning, stacklevel=1)
            raise RuntimeError("a broken decoder")
        return []


def _paradigm(speed: float, decoder) -> live000.Seed000Live:
    faults: list[tuple] = []
    engine = SimpleNamespace(sfreq_hz=FS_HZ, clock=SimpleNamespace(speed=speed),
                             fault=lambda *args: faults.append(args), faults=faults)
    paradigm = live000.Seed000Live(lab_config("seed000", "x", online=3), 0, engine)
    engine.buffer = SampleBuffer(len(paradigm.channels), 1.0 / FS_HZ, capacity_s=30.0)
    paradigm.decoder = decoder
    return paradigm


def _receive(paradigm, n_samples: int) -> None:
    buf = paradigm.engine.buffer
    start = buf.n_received
    stamps = (start + np.arange(n_samples)) / FS_HZ
    buf.extend(np.ones((n_samples, buf.n_channels)), stamps)


def _window(paradigm) -> int:
    return paradigm.n_rest + paradigm.n_mpe + paradigm.n_errp


def test_the_decoder_runs_once_a_trial_within_the_lead_and_not_before():
    decoder = CountingDecoder()
    paradigm = _paradigm(50.0, decoder)  # the lead: 2 ms at x50 and 200 Hz is 20 samples
    stop = _window(paradigm) + 100
    trial = {"release": 1.0}
    _receive(paradigm, stop - 21)
    paradigm._warm_up(trial, stop)
    assert decoder.calls == []
    _receive(paradigm, 1)
    paradigm._warm_up(trial, stop)
    paradigm._warm_up(trial, stop)
    n_ch = len(paradigm.channels)
    assert decoder.calls == [((1, n_ch, paradigm.n_mpe), (1, n_ch, _window(paradigm)))]
    _receive(paradigm, 20)
    paradigm._warm_up({"release": 2.0}, stop + 20)  # the next trial's
    assert len(decoder.calls) == 2


def test_at_real_time_the_lead_is_one_sample():
    decoder = CountingDecoder()
    paradigm = _paradigm(1.0, decoder)
    stop = _window(paradigm) + 10
    _receive(paradigm, stop - 2)
    paradigm._warm_up({"release": 1.0}, stop)
    assert decoder.calls == []
    _receive(paradigm, 1)
    paradigm._warm_up({"release": 1.0}, stop)
    assert len(decoder.calls) == 1


def test_nothing_is_warmed_in_calibration_or_before_a_whole_window_came():
    paradigm = _paradigm(50.0, None)
    _receive(paradigm, _window(paradigm))
    paradigm._warm_up({"release": 1.0}, _window(paradigm) + 1)  # no decoder: nothing to run
    assert paradigm._warmed_release is None
    decoder = CountingDecoder()
    short = _paradigm(50.0, decoder)
    _receive(short, _window(short) - 1)
    short._warm_up({"release": 1.0}, _window(short))
    assert decoder.calls == []


def test_the_loop_s_poll_warms_the_first_ready_trial_as_its_window_comes_due():
    decoder = CountingDecoder()
    paradigm = _paradigm(50.0, decoder)
    release = paradigm.n_rest + paradigm.n_mpe + 50  # the release's sample
    stop = release - paradigm.n_mpe - paradigm.n_rest + _window(paradigm)
    paradigm.ready.append({"release": release / FS_HZ})
    _receive(paradigm, stop - 21)
    paradigm.poll(0.0)
    assert decoder.calls == []
    _receive(paradigm, 1)
    paradigm.poll(0.0)
    assert len(decoder.calls) == 1


def test_a_failing_or_warning_decoder_reaches_neither_the_loop_nor_the_faults(recwarn):
    decoder = CountingDecoder(fail=True)
    paradigm = _paradigm(50.0, decoder)
    _receive(paradigm, _window(paradigm))
    paradigm.engine.buffer.extend(np.full((1, len(paradigm.channels)), np.nan),
                                  np.array([_window(paradigm) / FS_HZ]))
    paradigm._warm_up({"release": 1.0}, _window(paradigm) + 2)
    assert len(decoder.calls) == 1
    assert paradigm.engine.faults == [] and len(recwarn) == 0
