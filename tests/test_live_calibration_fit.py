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


def test_a_decoder_that_cannot_be_saved_goes_online_without_a_checkpoint(tmp_path,
                                                                         monkeypatch):
    """A full disk does not stop the session or make it calibrate for ever: the fault is
    told, no checkpoint confirms a file that is not there, a resume fits again."""
    paradigm = _paradigm(tmp_path)

    def full_disk(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(live001, "save_detector", full_disk)
    paradigm.restore(_calibration_trials(paradigm, N_CALIBRATION))
    paradigm._fitting.join(60.0)
    paradigm._finish_fit()
    assert paradigm.phase == "online"
    (kind, detail, action), = paradigm.engine.faults
    assert kind == "calibration" and "No space left" in detail and "in memory" in action
    assert paradigm.engine.store.load_checkpoint(paradigm.engine.run_id,
                                                 "seed001_calibration") is None
    paradigm.learner.close()


def test_seed000_s_fit_writes_both_detectors_off_the_loop_and_a_lone_one_is_refitted(
        tmp_path, monkeypatch):
    from neurocoach.experiments.live import seed000 as live000

    config = lab_config("seed000", "x", calibration=12, online=3)
    engine = _engine(tmp_path)
    engine.sfreq_hz = 200.0
    paradigm = live000.Seed000Live(config, 0, engine)
    rng = np.random.default_rng(3)
    n_ch, n = len(paradigm.channels), paradigm.n_rest + paradigm.n_mpe + paradigm.n_errp
    stored = []
    for trial in range(12):
        miss = trial % 2 == 1
        window = rng.normal(0.0, 1.0, (n_ch, n))
        window[:, paradigm.n_rest:paradigm.n_rest + paradigm.n_mpe] *= 0.3  # an ERD
        window[:, -paradigm.n_errp:] += 3.0 * miss  # an ErrP
        stored.append(({"trial": trial, "phase": "calibration", "excluded": False,
                        "truth": "miss" if miss else "hit"},
                       {"errp": window.astype(np.float32), "throw": rng.uniform(0, 1, 18)}))
    erd_path = engine.save_detector_path(live000._ERD)
    erd_path.write_bytes(b"the ERD file of a fit whose ErrP file never landed")
    (tmp_path / f".{erd_path.name}.x1.tmp").write_bytes(b"a save cut short")
    saved_on = []
    real_save = live000.save_detector

    def spy(*args, **kwargs):
        saved_on.append(threading.current_thread().name)
        return real_save(*args, **kwargs)

    monkeypatch.setattr(live000, "save_detector", spy)
    paradigm.restore(stored)
    assert paradigm.phase == "fitting"  # no checkpoint: fitted again, in the background
    paradigm._fitting.join(60.0)
    paradigm._finish_fit()
    assert saved_on == ["calibration-fit"] * 2 and paradigm.engine.faults == []
    assert paradigm.phase == "online"
    assert sorted(p.name for p in tmp_path.glob("*.skops")) == ["erd_detector.skops",
                                                                "errp_detector.skops"]
    assert not list(tmp_path.glob(".*.tmp"))
    for name in (live000._ERD, live000._ERRP):
        load_detector(engine.save_detector_path(name), channels=list(paradigm.channels),
                      sfreq_hz=200.0)
    # a checkpoint whose ErrP file is gone: fitted again, not a crash on loading it
    engine.save_detector_path(live000._ERRP).unlink()
    again = live000.Seed000Live(config, 0, engine)
    again.restore(stored)
    assert again.phase == "fitting"
    again._fitting.join(60.0)
    again._finish_fit()
    assert again.phase == "online" and engine.save_detector_path(live000._ERRP).exists()
