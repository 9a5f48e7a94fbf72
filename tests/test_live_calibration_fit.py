"""A live session's calibration fit: off the loop's thread, its files whole or absent.

The paradigm runs here against a stand-in for the session (a real run store, no streams):
what is checked is where the fit and its detector files happen, not the LSL loop, which
``test_live_session.py`` drives end to end.
"""

from __future__ import annotations

import threading
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from live_helpers import lab_config
from neurocoach._validate import InputError
from neurocoach.eeg import persistence
from neurocoach.eeg.persistence import load_detector
from neurocoach.experiments.live import seed001 as live001
from neurocoach.store import run_store

N_CALIBRATION = 25  # the least a seed-001 session calibrates on


def _engine(tmp_path):
    store = run_store.create(tmp_path, ("live", {}, 0))
    faults: list[tuple] = []
    return SimpleNamespace(
        sfreq_hz=256.0, buffer_s=30.0, store=store, run_id=store.run()["run_id"], rng_seed=0,
        save_detector_path=lambda name: tmp_path / f"{name}.skops",
        fault=lambda *args: faults.append(args), faults=faults)


def _calibration_trials(paradigm, n: int) -> list[tuple[dict, dict]]:
    """Stored calibration trials whose epochs differ by basket (a decodable calibration)."""
    rng = np.random.default_rng(5)
    n_ch = len(paradigm.channels)
    stored = []
    for trial, basket in enumerate(paradigm.calibration_order[:n]):
        epoch = rng.normal(0.0, 1.0, (n_ch, paradigm.n_epoch)) + 2.0 * (basket - 2)
        stored.append(({"trial": trial, "phase": "calibration", "excluded": False,
                        "action": basket}, {"epoch": epoch.astype(np.float32)}))
    return stored


def _paradigm(tmp_path):
    return live001.Seed001Live(lab_config("seed001", "x", calibration=N_CALIBRATION, online=3),
                               0, _engine(tmp_path))


def test_a_resumed_calibration_is_fitted_and_saved_while_the_loop_reads_on(tmp_path,
                                                                          monkeypatch):
    paradigm = _paradigm(tmp_path)
    path = paradigm.engine.save_detector_path(live001._DECODER)
    path.write_bytes(b"a fit's file that no checkpoint confirms")
    gate, saved_on, released = threading.Event(), [], []
    real_save = live001.save_detector

    def gated_save(*args, **kwargs):
        saved_on.append(threading.current_thread().name)
        released.append(gate.wait(10.0))  # False if the resume waited for the fit
        return real_save(*args, **kwargs)

    monkeypatch.setattr(live001, "save_detector", gated_save)
    paradigm.restore(_calibration_trials(paradigm, N_CALIBRATION))
    try:
        assert paradigm.phase == "fitting", "the resume waited for the fit"
        assert not path.exists(), "the unconfirmed file was kept"
    finally:
        gate.set()
    paradigm._fitting.join(60.0)
    paradigm._finish_fit()
    assert saved_on == ["calibration-fit"] and released == [True]
    assert paradigm.phase == "online" and paradigm.engine.faults == []
    n_trials, arrays = paradigm.engine.store.load_checkpoint(paradigm.engine.run_id,
                                                             "seed001_calibration")
    assert n_trials == N_CALIBRATION and arrays["confusion"].shape == (5, 5)
    loaded, header = load_detector(path, channels=list(paradigm.channels), sfreq_hz=256.0)
    X = np.stack([w["epoch"] for _, w in _calibration_trials(paradigm, N_CALIBRATION)])
    np.testing.assert_array_equal(loaded.predict(X), paradigm.decoder.predict(X))
    assert header["task"] == "errp5"
    paradigm.learner.close()


def test_a_resume_with_decided_moves_fits_before_it_replays_them(tmp_path):
    paradigm = _paradigm(tmp_path)
    stored = _calibration_trials(paradigm, N_CALIBRATION)
    probe = live001.LearnerThread("q_learning", 3, np.full((5, 5), 0.2),
                                  live001.keyed_generator(0, 9, 0))
    first = probe.next_action()  # the basket the session's learner asks for first
    probe.close()
    stored.append(({"trial": N_CALIBRATION, "phase": "online", "excluded": False,
                    "action": first, "decoded_class": 2, "reward": 1.0}, None))
    paradigm.restore(stored)
    assert paradigm.phase == "online" and paradigm.n_online == 1
    assert paradigm.moves == [(first, 1.0)] and paradigm.engine.faults == []
    paradigm.learner.close()


def test_a_detector_whose_dump_fails_leaves_no_file(tmp_path, monkeypatch):
    import skops.io

    def failing_dump(obj, file):
        handle = open(file, "wb") if isinstance(file, (str, Path)) else file  # noqa: SIM115
        handle.write(b"PK\x03\x04 half an archive")
        handle.flush()
        raise OSError("disk full")

    monkeypatch.setattr(skops.io, "dump", failing_dump)
    from sklearn.discriminant_analysis import LinearDiscriminantAnalysis

    lda = LinearDiscriminantAnalysis().fit([[0.0], [1.0], [0.1], [0.9]], [0, 1, 0, 1])
    target = tmp_path / "errp.skops"
    with pytest.raises(OSError, match="disk full"):
        persistence.save_detector(target, lda, channels=["Cz"], sfreq_hz=256.0)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    persistence.save_detector(target, lda, channels=["Cz"], sfreq_hz=256.0)
    with pytest.raises(InputError, match="never overwritten"):
        persistence.save_detector(target, lda, channels=["Cz"], sfreq_hz=256.0)
