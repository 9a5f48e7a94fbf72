"""Seed 001 commands no move while its causal filters settle, and says so when the EEG
keeps them from ever settling (a channel NaN for good): the paradigm against a stand-in
for the session (a real EEG buffer and run store, no streams)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from live_helpers import lab_config
from neurocoach.bci.live.buffer import SampleBuffer
from neurocoach.experiments.live import seed001 as live001
from neurocoach.store import run_store

FS_HZ = 256


def _paradigm(tmp_path):
    store = run_store.create(tmp_path, ("live", {}, 0))
    faults: list[tuple] = []
    engine = SimpleNamespace(
        sfreq_hz=float(FS_HZ), buffer_s=30.0, store=store, run_id=store.run()["run_id"],
        rng_seed=0, save_detector_path=lambda name: tmp_path / f"{name}.skops",
        fault=lambda *args: faults.append(args), faults=faults)
    paradigm = live001.Seed001Live(lab_config("seed001", "x", calibration=25, online=3), 0,
                                   engine)
    engine.buffer = SampleBuffer(len(paradigm.channels), 1.0 / FS_HZ, capacity_s=30.0)
    commanded: list[float] = []
    paradigm._command = commanded.append  # the stamp it would command a move at
    return paradigm, commanded


def _seconds(paradigm, n_s: int, rng, nan_every: int | None = None) -> None:
    """Feed ``n_s`` seconds of EEG a second at a time, polling after each."""
    n_ch = len(paradigm.channels)
    for _ in range(n_s):
        first = paradigm.engine.buffer.n_received
        x = rng.normal(0.0, 10.0, (FS_HZ, n_ch))
        if nan_every:
            x[::nan_every, 3] = np.nan
        stamps = (first + np.arange(FS_HZ)) / FS_HZ
        paradigm.engine.buffer.extend(x, stamps)
        paradigm.on_eeg(x, stamps)
        paradigm.poll(0.0)


def test_the_first_move_waits_for_the_filters_to_settle(tmp_path):
    paradigm, commanded = _paradigm(tmp_path)
    rng = np.random.default_rng(0)
    _seconds(paradigm, 3, rng)
    assert commanded == []  # 3 s of settling, and the epoch starts 0.2 s before the onset
    _seconds(paradigm, 1, rng)
    assert len(commanded) == 1 and paradigm.engine.faults == []


def test_eeg_that_never_lets_them_settle_is_reported_once_and_commands_nothing(tmp_path):
    paradigm, commanded = _paradigm(tmp_path)
    rng = np.random.default_rng(1)
    _seconds(paradigm, 12, rng, nan_every=FS_HZ // 2)  # a NaN sample twice a second
    assert commanded == []
    assert [f[0] for f in paradigm.engine.faults] == ["eeg unusable"]
    assert "no move is commanded" in paradigm.engine.faults[0][2]
    _seconds(paradigm, 4, rng)  # usable from 12 s on: the last NaN (11.5 s) settles by 14.5
    assert commanded and commanded[0] >= 14.5 + 0.2
    assert len(paradigm.engine.faults) == 1
