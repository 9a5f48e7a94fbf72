"""``decode benchmark --paradigm errp``: error vs correct on the public datasets' layouts.

Simulated seed-001 observers (high SNR, 12 electrodes, so that the test is fast) are
written in the native layouts of BNCI 013-2015 (``SubjectNN_sK.mat``) and the Kaggle
NER 2015 challenge (``Data_SNN_SessNN.csv`` + ``TrainLabels.csv``, 200 Hz), read back
by ``read_dataset`` and decoded with 10-fold CV: the decoders must find the simulated
ErrP (balanced accuracy well above 0.5), and a label-permutation test must not.
"""

from __future__ import annotations

import json

import mne
import numpy as np
import pytest
import scipy.io

from neurocoach._validate import InputError
from neurocoach.eeg.io import simulate_dataset
from neurocoach.experiments.decode.benchmark import BenchmarkConfig, run_benchmark

CHANNELS = ["Fp1", "Fp2", "F7", "F8", "Fz", "FCz", "C3", "Cz", "C4", "CPz", "Pz", "Oz"]


@pytest.fixture(autouse=True)
def _quick_ica(monkeypatch):
    """The ICA in the folds fitted on every 4th sample, 200 iterations (the layouts are
    what these tests check; the ICA's own tests are test_eeg_filters_artifacts.py's)."""
    import functools

    import neurocoach.experiments.decode.errp as errp

    monkeypatch.setattr(errp, "OcularICA", functools.partial(errp.OcularICA, decim=4,
                                                             max_iter=200))


@pytest.fixture(scope="module")
def observer():
    """One simulated observer, 2 runs of 50 movements (about 20 correct, 80 errors)."""
    recs = simulate_dataset("seed001", 1, 3, n_sessions=1, runs_per_session=2, snr=8.0)
    raw = recs[0].raw.copy().pick(CHANNELS)
    return raw


def _bnci_struct(raw: mne.io.BaseRaw) -> dict:
    fs = raw.info["sfreq"]
    pos, typ = [], []
    for onset, desc in zip(raw.annotations.onset, raw.annotations.description, strict=True):
        if desc == "countdown":
            continue
        pos.append(int(round((onset - raw.first_time) * fs)) + 1)
        typ.append(5 if desc == "correct" else 6)
    return {"eeg": raw.get_data().T * 1e6,
            "header": {"SampleRate": fs,
                       "Label": np.array(list(raw.ch_names) + ["Status"], dtype=object),
                       "EVENT": {"POS": np.array(pos), "TYP": np.array(typ)}}}


def _row(result: dict, classifier: str, feature_start: str) -> dict:
    return next(r for r in result["tables"]["classifiers"]
                if r["classifier"] == classifier and r["feature"].startswith(feature_start)
                and r["participant"] != "all")


def test_bnci_layout_through_the_errp_benchmark(tmp_path, observer):
    data = tmp_path / "bnci"
    data.mkdir()
    runs = np.empty(1, dtype=object)
    runs[0] = _bnci_struct(observer)
    scipy.io.savemat(data / "Subject01_s1.mat", {"run": runs})
    out = tmp_path / "out"
    out.mkdir()
    totals, done = [], []
    result = run_benchmark(BenchmarkConfig("errp", data=str(data)), out, rng_seed=0,
                           advance=done.append, on_total=totals.append)
    assert totals == [sum(done)] == [3 + 1]  # three candidates, then the permutations
    assert result["paradigm"] == "errp" and result["n_subjects"] == 1
    assert result["class_counts"]["error"] > result["class_counts"]["correct"] >= 10
    assert result["cv"]["n_splits"] == 10
    lda = _row(result, "lda_shrinkage", "EEG 0.15")
    assert lda["balanced_accuracy"] > 0.65, lda
    ica = _row(result, "lda_shrinkage", "ocular ICA in folds")
    assert ica["accuracy"] is not None and ica["source"] == "ours, ICA in folds"
    assert result["ica_proxies"] == ["Fp1", "Fp2", "F7", "F8"]
    perm = result["tables"]["permutation_errp_lda"]
    assert perm["p_value"] < 0.2
    on_disk = json.loads((out / "benchmark.json").read_text())
    expected = json.loads(json.dumps(result["tables"]["classifiers"]))
    assert on_disk["tables"]["classifiers"] == expected
    assert (out / "errp_classifiers.csv").exists() and (out / "errp_grand_average.png").exists()


def test_kaggle_layout_resampled_and_with_eog(tmp_path, observer, monkeypatch):
    raw = observer.copy().resample(200.0, verbose="error")  # the challenge's rate
    data = tmp_path / "kaggle"
    data.mkdir()
    x = raw.get_data() * 1e6
    fb = np.zeros(raw.n_times)
    ids = []
    for k, (onset, desc) in enumerate((o, d) for o, d in zip(
            raw.annotations.onset, raw.annotations.description, strict=True)
            if d != "countdown"):
        fb[int(round((onset - raw.first_time) * 200.0))] = 1
        ids.append(f"S01_Sess01_FB{k + 1:03d},{1 if desc == 'correct' else 0}")
    eog = x[raw.ch_names.index("Fp1")] - x[raw.ch_names.index("Fp2")]
    table = np.column_stack([np.arange(raw.n_times) / 200.0, x.T, eog, fb])
    header = ["Time"] + raw.ch_names + ["EOG", "FeedBackEvent"]
    np.savetxt(data / "Data_S01_Sess01.csv", table, delimiter=",", header=",".join(header),
               comments="", fmt="%.5f")
    (data / "TrainLabels.csv").write_text("IdFeedBack,Prediction\n" + "\n".join(ids) + "\n")
    out = tmp_path / "out"
    out.mkdir()
    import neurocoach.experiments.decode.errp as errp

    monkeypatch.setattr(errp, "N_PERMUTATIONS", {"small": 2, "paper": 2})  # not checked here
    result = run_benchmark(BenchmarkConfig("errp", data=str(data)), out, rng_seed=0)
    assert result["ica_proxies"] == ["EOG"]  # a real EOG channel beats frontal proxies
    assert "EOG" in result["channels"]
    lda = _row(result, "lda_shrinkage", "EEG 0.15")
    assert lda["balanced_accuracy"] > 0.65, lda


def _relabelled(raw):
    raw = raw.copy()
    raw.set_annotations(mne.Annotations([1.0, 2.0], [0, 0], ["stim", "stim"]))
    return raw


@pytest.mark.parametrize("make, message", [
    (_relabelled, "no annotation tagged 'correct' or 'error'"),
    (lambda raw: raw.copy().crop(tmax=30.0), "10-fold CV needs at least 10 of each class"),
])
def test_errp_refuses_bad_recordings_and_writes_nothing(tmp_path, observer, make, message):
    data = tmp_path / "data"
    data.mkdir()
    make(observer).save(data / "sub-01_ses-01_raw.fif", verbose="error")
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(InputError, match=message):
        run_benchmark(BenchmarkConfig("errp", data=str(data)), out)
    assert list(out.iterdir()) == []  # nothing written


@pytest.mark.parametrize("fmt", ["bids", "edf", "brainvision", "fif"])
@pytest.mark.parametrize("paradigm", ["seed000", "seed001"])
def test_every_format_data_simulate_writes_reads_back_as_errp(tmp_path, paradigm, fmt):
    """neurocoach's own files through the errp path: hierarchical tags ('error/small/left',
    'flight/error') count as MNE's epochs['error'] counts them, in every format."""
    from neurocoach.eeg.io import read_dataset, write_dataset
    from neurocoach.eeg.simulate import raw_to_trials
    from neurocoach.experiments.decode.errp import errp_epochs, prepare_errp_raw

    recs = simulate_dataset(paradigm, 1, 0, n_sessions=1, trials_per_session=12,
                            runs_per_session=1)
    if paradigm == "seed000":
        errors = int(raw_to_trials(recs[0].raw)[2].sum())
        correct = 12 - errors
    else:
        desc = list(recs[0].raw.annotations.description)
        errors = sum(d.startswith("error/") for d in desc)
        correct = desc.count("correct")
    write_dataset(recs, tmp_path / "data", fmt) if (tmp_path / "data").mkdir() is None \
        else None
    _, back = read_dataset(tmp_path / "data")
    _, y, *_ = errp_epochs(prepare_errp_raw(back[0].raw, fmt), fmt)
    assert np.bincount(y, minlength=2).tolist() == [correct, errors]
    assert errors > 0 and correct > 0


def test_a_description_tagged_both_ways_is_refused():
    from neurocoach.experiments.decode.errp import feedback_classes

    assert feedback_classes(["error/small/left", "correct", "flight/error", "go"], "r") == {
        "correct": 0, "error/small/left": 1, "flight/error": 1}
    with pytest.raises(InputError, match="'correct/error' is tagged both"):
        feedback_classes(["correct/error"], "r")
