"""Tests of neurocoach.eeg.io: simulated datasets written as files and read back (MNE's
and mne-bids' readers), XDF through pyxdf, and the native layouts of BNCI 013-2015 and
the Kaggle NER 2015 challenge, built here in small synthetic files."""

from __future__ import annotations

from pathlib import Path

import mne
import numpy as np
import pytest
import scipy.io

from neurocoach._validate import InputError
from neurocoach.eeg.io import (
    FORMATS,
    read_bnci2015_013,
    read_dataset,
    read_kaggle_ner2015,
    read_raw,
    read_xdf,
    simulate_dataset,
    write_dataset,
)
from neurocoach.eeg.simulate import raw_to_trials
from neurocoach.eeg.simulate_seed001 import seed001_epochs
from xdf_files import marker_stream, numeric_stream, write_xdf


@pytest.fixture(scope="module")
def seed000_recs():
    done = []
    recs = simulate_dataset("seed000", 2, 0, n_sessions=1, trials_per_session=6,
                            advance=done.append)
    assert sum(done) == len(recs) == 2  # data simulate's bar: one step per recording
    return recs


@pytest.fixture(scope="module")
def seed001_recs():
    return simulate_dataset("seed001", 1, 0, n_sessions=1, runs_per_session=1)


@pytest.mark.parametrize("fmt", FORMATS)
def test_seed000_round_trip_through_every_format(tmp_path, seed000_recs, fmt):
    done = []
    written = write_dataset(seed000_recs, tmp_path, fmt, rng_seed=0, advance=done.append)
    assert len(written) == 2 and all(p.exists() for p in written)
    assert sum(done) == 2  # data simulate's bar: one step per file
    paradigm, back = read_dataset(tmp_path)
    assert paradigm == "seed000" and [r.subject for r in back] == ["01", "02"]
    for a, b in zip(seed000_recs, back, strict=True):
        # an independent reader (MNE / mne-bids) opens what we wrote
        assert b.raw.info["sfreq"] == 200.0
        xa, erd_a, errp_a = raw_to_trials(a.raw)
        xb, erd_b, errp_b = raw_to_trials(b.raw)
        np.testing.assert_array_equal(errp_a, errp_b)
        np.testing.assert_array_equal(erd_a, erd_b)
        tol = 0.01e-6 if fmt == "edf" else 1e-9  # EDF stores 16-bit integers
        np.testing.assert_allclose(xb, xa, atol=tol)
    with pytest.raises(InputError, match="already holds files"):
        write_dataset(seed000_recs, tmp_path, fmt)


def test_bids_events_name_the_outcome(tmp_path, seed001_recs):
    write_dataset(seed001_recs, tmp_path, "bids")
    events = next(tmp_path.rglob("*_events.tsv")).read_text().splitlines()
    header = events[0].split("\t")
    trial_type = {line.split("\t")[header.index("trial_type")] for line in events[1:]}
    assert {"correct", "error/large/left", "error/small/right"} <= trial_type
    assert (tmp_path / "dataset_description.json").exists()
    paradigm, back = read_dataset(tmp_path)
    assert paradigm == "seed001"
    Xa, ya, _ = seed001_epochs(seed001_recs[0].raw)
    Xb, yb, _ = seed001_epochs(back[0].raw)
    np.testing.assert_array_equal(ya, yb)
    np.testing.assert_allclose(Xb, Xa, atol=1e-9)


def test_plain_directory_of_mne_files(tmp_path, seed001_recs):
    raw = seed001_recs[0].raw.copy().crop(tmax=20)
    raw.export(tmp_path / "sub-07_ses-02_eeg.edf", fmt="edf", verbose="error")
    _, recs = read_dataset(tmp_path)
    assert (recs[0].subject, recs[0].session) == ("07", "02")
    assert "correct" in set(recs[0].raw.annotations.description) or \
        "error/large/left" in set(recs[0].raw.annotations.description)


# --------------------------------------------------------------------------- XDF


def _write_xdf(path: Path, eeg: np.ndarray, fs: float, markers: list[tuple[float, str]],
               t0: float = 100.0) -> None:
    """EEG (microvolts, n_channels x n) at ``fs`` and string markers, clock from ``t0``."""
    labels = "".join(f"<channel><label>C{i}</label><unit>microvolts</unit></channel>"
                     for i in range(eeg.shape[0]))
    write_xdf(path, [
        numeric_stream("amp", "EEG", t0 + np.arange(eeg.shape[1]) / fs, eeg.T, fs,
                       f"<desc><channels>{labels}</channels></desc>"),
        marker_stream([t0 + t for t, _ in markers], [m for _, m in markers])])


def test_xdf_eeg_and_markers(tmp_path):
    rng = np.random.default_rng(0)
    eeg = rng.normal(0, 10, (3, 500))  # microvolts
    path = tmp_path / "rec.xdf"
    _write_xdf(path, eeg, 100.0, [(1.0, "error"), (2.5, "correct")])
    raw = read_xdf(path)
    assert raw.ch_names == ["C0", "C1", "C2"] and raw.info["sfreq"] == 100.0
    np.testing.assert_allclose(raw.get_data(), eeg * 1e-6, rtol=1e-9)
    np.testing.assert_allclose(raw.annotations.onset, [1.0, 2.5], atol=0.011)
    assert list(raw.annotations.description) == ["error", "correct"]
    assert read_raw(path).n_times == 500
    bad = tmp_path / "late.xdf"
    _write_xdf(bad, eeg, 100.0, [(9.0, "error")])
    with pytest.raises(InputError, match="outside the EEG recording"):
        read_xdf(bad)
    trunc = tmp_path / "trunc.xdf"
    trunc.write_bytes(path.read_bytes()[:7])
    with pytest.raises(InputError, match="trunc.xdf"):
        read_xdf(trunc)


# --------------------------------------------------------------------------- BNCI


def _bnci_run(rng, n=2048, fs=512.0, labels=("Fz", "FCz", "Cz", "CPz")):
    pos = np.array([200, 700, 1200, 1700])
    typ = np.array([5, 6, 9, 10])
    return {"eeg": rng.normal(0, 10, (n, len(labels))),
            "header": {"SampleRate": fs, "Label": np.array(list(labels) + ["Status"],
                                                           dtype=object),
                       "EVENT": {"POS": pos, "TYP": typ}}}


def test_bnci_2015_013_layout(tmp_path):
    rng = np.random.default_rng(1)
    runs = np.empty(2, dtype=object)
    runs[0], runs[1] = _bnci_run(rng), _bnci_run(rng)
    path = tmp_path / "Subject03_s2.mat"
    scipy.io.savemat(path, {"run": runs})
    raws = read_bnci2015_013(path)
    assert len(raws) == 2 and raws[0].ch_names == ["Fz", "FCz", "Cz", "CPz"]
    assert raws[0].info["sfreq"] == 512.0
    assert list(raws[0].annotations.description) == ["correct", "error", "error", "correct"]
    np.testing.assert_allclose(raws[0].annotations.onset, (np.array([200, 700, 1200, 1700])
                                                           - 1) / 512.0, atol=1e-6)
    mat = scipy.io.loadmat(path, struct_as_record=False, squeeze_me=True)
    np.testing.assert_allclose(raws[1].get_data(), mat["run"][1].eeg.T * 1e-6)
    _, recs = read_dataset(tmp_path)
    assert [(r.subject, r.session) for r in recs] == [("03", "2"), ("03", "2")]
    broken = tmp_path / "Subject04_s1.mat"
    broken.write_bytes(path.read_bytes()[:100])
    with pytest.raises(InputError, match="Subject04_s1.mat"):
        read_bnci2015_013(broken)


# --------------------------------------------------------------------------- Kaggle


def _kaggle_csv(path: Path, rng, n=1000, fb=(100, 400, 800)):
    names = ["Time", "Fp1", "Cz", "P08", "EOG", "FeedBackEvent"]
    data = np.zeros((n, len(names)))
    data[:, 0] = np.arange(n) / 200.0
    data[:, 1:5] = rng.normal(0, 10, (n, 4))
    data[list(fb), 5] = 1
    with open(path, "w") as handle:
        handle.write(",".join(names) + "\n")
        for row in data:
            handle.write(",".join(f"{v:.6f}" for v in row) + "\n")
    return data


def test_kaggle_ner2015_layout(tmp_path):
    rng = np.random.default_rng(2)
    data = _kaggle_csv(tmp_path / "Data_S02_Sess01.csv", rng)
    (tmp_path / "TrainLabels.csv").write_text(
        "IdFeedBack,Prediction\nS02_Sess01_FB001,1\nS02_Sess01_FB002,0\nS02_Sess01_FB003,1\n")
    raw = read_kaggle_ner2015(tmp_path / "Data_S02_Sess01.csv")
    assert raw.ch_names == ["Fp1", "Cz", "PO8", "EOG"] and raw.info["sfreq"] == 200.0
    assert raw.get_channel_types()[-1] == "eog"
    assert list(raw.annotations.description) == ["correct", "error", "correct"]
    np.testing.assert_allclose(raw.annotations.onset, [0.5, 2.0, 4.0])
    np.testing.assert_allclose(raw.get_data()[:3], data[:, 1:4].T * 1e-6, atol=1e-12)
    _, recs = read_dataset(tmp_path)
    assert len(recs) == 1 and recs[0].subject == "02"
    (tmp_path / "TrainLabels.csv").write_text("IdFeedBack,Prediction\nS09_Sess01_FB001,1\n")
    with pytest.raises(InputError, match="no label for feedback S02_Sess01_FB001"):
        read_kaggle_ner2015(tmp_path / "Data_S02_Sess01.csv")


# --------------------------------------------------------------------------- bad input


def test_bad_files_name_themselves(tmp_path):
    info = mne.create_info(["Cz", "Pz"], 100.0, "eeg")
    flat = mne.io.RawArray(np.r_[np.random.default_rng(0).normal(size=(1, 300)) * 1e-5,
                                 np.zeros((1, 300))], info, verbose="error")
    flat.save(tmp_path / "flat_raw.fif", verbose="error")
    with pytest.raises(InputError, match="flat_raw.fif.*Pz is flat"):
        read_raw(tmp_path / "flat_raw.fif")
    nan = flat.get_data()
    nan[0, 10] = np.nan
    mne.io.RawArray(nan, info, verbose="error").save(tmp_path / "nan_raw.fif",
                                                      verbose="error")
    with pytest.raises(InputError, match="Cz has a NaN"):
        read_raw(tmp_path / "nan_raw.fif")
    (tmp_path / "cut.edf").write_bytes(b"0       garbage")
    with pytest.raises(InputError, match="cut.edf.*truncated"):
        read_raw(tmp_path / "cut.edf")
    with pytest.raises(InputError, match="unknown extension"):
        read_raw(tmp_path / "x.txt") if (tmp_path / "x.txt").write_text("1") else None
    with pytest.raises(InputError, match="no recording found"):
        read_dataset(tmp_path / "empty") if (tmp_path / "empty").mkdir() is None else None


def test_an_edf_cut_short_is_refused(tmp_path):
    """An EDF whose header promises more records than the file holds (MNE warns, then
    reads what is there) is refused; the whole file reads."""
    info = mne.create_info(["Cz", "Pz"], 100.0, "eeg")
    data = np.random.default_rng(0).normal(size=(2, 2000)) * 1e-5
    mne.io.RawArray(data, info, verbose="error").export(tmp_path / "whole.edf",
                                                        verbose="error")
    whole = (tmp_path / "whole.edf").read_bytes()
    assert read_raw(tmp_path / "whole.edf").n_times == 2000
    (tmp_path / "half.edf").write_bytes(whole[: len(whole) * 2 // 3])
    with pytest.raises(InputError, match="half.edf: its header promises more data"):
        read_raw(tmp_path / "half.edf")


@pytest.mark.parametrize("paradigm, trials, runs", [("seed000", 6, 2), ("seed001", 2, 1)])
def test_the_memory_estimate_is_what_the_simulator_holds(paradigm, trials, runs):
    from neurocoach.eeg.io.dataset import dataset_bytes, simulate_dataset

    recs = simulate_dataset(paradigm, 1, 0, n_sessions=2, trials_per_session=trials,
                            runs_per_session=runs)
    held = sum(r.raw.get_data().nbytes for r in recs)
    assert dataset_bytes(paradigm, 1, 2, trials, runs) == held
