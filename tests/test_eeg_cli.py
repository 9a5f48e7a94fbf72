"""Tests of the EEG commands (neurocoach.cli.eeg) and the decoding benchmark's output."""

from __future__ import annotations

import json

import numpy as np
import pytest
from threadpoolctl import threadpool_limits
from typer.testing import CliRunner

from neurocoach._validate import InputError
from neurocoach.cli.eeg import data_app, decode_app
from neurocoach.eeg.io import read_dataset

runner = CliRunner()


@pytest.fixture(autouse=True)
def _one_blas_thread():
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def test_data_simulate_writes_readable_files_and_never_overwrites(tmp_path):
    out = tmp_path / "ds"
    res = runner.invoke(data_app, ["--paradigm", "seed001", "--subjects", "1", "--sessions",
                                   "1", "--runs", "1", "--format", "brainvision", "--out",
                                   str(out)])
    assert res.exit_code == 0, res.output
    assert "wrote 1 brainvision recordings" in res.output
    assert len(list(out.rglob("*.vhdr"))) == 1
    desc = json.loads((out / "neurocoach_dataset.json").read_text())
    assert desc["paradigm"] == "seed001" and desc["simulator"][0]["sfreq_hz"] == 256.0
    paradigm, recs = read_dataset(out)
    assert paradigm == "seed001" and len(recs[0].raw.ch_names) == 32
    res = runner.invoke(data_app, ["--paradigm", "seed001", "--out", str(out)])
    assert isinstance(res.exception, InputError) and "already holds files" in str(res.exception)
    res = runner.invoke(data_app, ["--paradigm", "seed002", "--out", str(tmp_path / "x")])
    assert isinstance(res.exception, InputError) and "--paradigm" in str(res.exception)


def test_seed001_benchmark_tables_on_a_small_dataset(tmp_path, monkeypatch):
    # three boosting rounds keep this short; the protocol and the outputs are the same
    import neurocoach.eeg.decoders as decoders
    import neurocoach.experiments.decode.benchmark as bench
    from neurocoach.eeg.io import simulate_dataset, write_dataset

    real = decoders.make_classifier
    for module in (decoders, bench):
        monkeypatch.setattr(module, "make_classifier",
                            lambda name, **kw: real(name, **({"n_estimators": 3} | kw)))
    monkeypatch.setattr(bench, "N_PERMUTATIONS", {"small": 2, "paper": 2})
    data = tmp_path / "data"
    data.mkdir()
    # EDF holds no electrode positions: the topographies place the channels on the
    # 10-20 template (this crashed with "No digitization points found")
    write_dataset(simulate_dataset("seed001", 2, 1, n_sessions=1, runs_per_session=1), data,
                  "edf")
    out = tmp_path / "bench"
    out.mkdir()
    totals, done = [], []
    result = bench.run_benchmark(bench.BenchmarkConfig("seed001", data=str(data)), out,
                                 rng_seed=1, advance=done.append, on_total=totals.append)
    assert totals == [sum(done)] == [2 * 2 * 6 + 1]  # the bar's total is what it counts
    assert result["n_trials"] == 100 and result["n_subjects"] == 2
    assert (out / "seed001_topographies.png").stat().st_size > 1000
    conf = result["tables"]["confusion"]
    assert len(conf) == 2
    for mat in conf.values():
        np.testing.assert_allclose(np.sum(mat, axis=1), 1.0)
        assert np.shape(mat) == (5, 5)
    rows = result["tables"]["classifiers"]
    assert {r["detector"] for r in rows} == {"errp5", "errp"}
    anova = [r for r in rows if r["feature"].startswith("ANOVA-chosen")]
    assert len(anova) == 4 and all(r["accuracy"] is not None for r in anova)
    for r in rows:
        if r["detector"] == "errp5":
            assert r["auc"] is None and r["sensitivity"] is None
        else:
            assert r["auc"] is not None
    derived = next(iter(result["tables"]["derived"].values()))
    assert set(derived) == {"left_vs_right", "large", "small", "correct"}
    assert result["seed_reported"]["derived"]["P1"]["large"] == pytest.approx(0.7208, abs=1e-4)
    for name in ("seed001_classifiers.csv", "seed001_confusion.csv", "seed001_erp_cz_anova.png",
                 "seed001_topographies.png", "seed001_confusion.png"):
        assert (out / name).stat().st_size > 0


def test_decode_benchmark_seed000_on_a_written_dataset(tmp_path, monkeypatch):
    # a smaller SVM grid and fewer permutations keep this test short; the full grid
    # is the benchmark's default (tested in test_eeg_decoders)
    import neurocoach.eeg.decoders as decoders
    import neurocoach.experiments.decode.benchmark as bench

    grid = {"rbf": {"C": (1.0,), "sigma": (2.0,)}, "poly": {"C": (1.0,), "degree": (3,)}}
    for module in (decoders, bench):
        monkeypatch.setattr(module, "SVM_GRID", grid)
    monkeypatch.setattr(bench, "N_PERMUTATIONS", {"small": 2, "paper": 2})
    real_run, progress = bench.run_benchmark, {"total": [], "done": []}

    def counted(*args, advance, on_total, **kwargs):  # what the command's bar is told
        return real_run(*args, **kwargs, on_total=lambda n: progress["total"].append(n),
                        advance=lambda k: (progress["done"].append(k), advance(k)))

    monkeypatch.setattr(bench, "run_benchmark", counted)
    data = tmp_path / "data"
    res = runner.invoke(data_app, ["--paradigm", "seed000", "--subjects", "2", "--sessions",
                                   "1", "--trials", "14", "--format", "edf", "--out",
                                   str(data)])
    assert res.exit_code == 0, res.output
    out = tmp_path / "bench"
    res = runner.invoke(decode_app, ["--paradigm", "seed000", "--data", str(data), "--out",
                                     str(out), "--seed", "3"])
    assert res.exit_code == 0, res.output
    assert progress["total"] == [sum(progress["done"])] == [4 * (6 + 2 + 1) + 3 + 1]
    assert "svm_rbf (seed's)" in res.output and "96.15%" in res.output
    # issue 25 item 4: readable at 80 columns, nothing cut, the features named in captions
    table_lines = [line for line in res.output.splitlines() if line[:1] in "┏┃┡│└"]
    assert "…" not in res.output and max(len(line) for line in table_lines) <= 80
    assert "F1: wc" in res.output
    result = json.loads((out / "benchmark.json").read_text())
    for key in ("paradigm", "n_trials", "n_subjects", "cv", "rng_seed", "config", "versions",
                "tables", "seed_reported"):
        assert key in result, key
    assert result["n_trials"] == 28 and result["n_subjects"] == 2 and result["rng_seed"] == 3
    rows = result["tables"]["classifiers"]
    assert {r["detector"] for r in rows} == {"erd", "errp"}
    for r in rows:
        for key in ("feature", "classifier", "accuracy", "balanced_accuracy", "auc",
                    "sensitivity", "specificity", "ci95"):
            assert key in r
        if r["accuracy"] is None:  # e.g. QDA with fewer trials than features: reported
            assert "not full rank" in r["error"]
            continue
        assert 0.0 <= r["accuracy"] <= 1.0 and r["ci95"][0] <= r["ci95"][1]
    assert sum(r["accuracy"] is not None for r in rows) >= 20
    assert len(result["tables"]["svm_grid"]) == 2 * 2 * 2
    nested = [r for r in rows if r["classifier"] == "svm (Table III grid, nested CV)"]
    assert len(nested) == 4  # erd/errp x wavelet/AAR
    assert len(result["tables"]["permutation_errp_ours"]["permutation_scores"]) == 2
    assert result["seed_reported"]["table_ii"]["svm"]["errp"]["aar"] == pytest.approx(0.9678)
    # the seed's Table II value drawn beside each of its pairs (seed000_classifiers.png)
    from neurocoach.report.decode_tables import seed_accuracy

    (seed_svm,) = [r for r in rows if r["classifier"] == "svm_rbf (seed's)"
                   and r["feature"] == "wc" and r["cv"] == "stratified"]
    assert seed_accuracy("seed000", result["seed_reported"], seed_svm) == pytest.approx(0.9615)
    ours = [r for r in rows if r["classifier"] == "xdawn_ts_lr"]
    assert ours and seed_accuracy("seed000", result["seed_reported"], ours[0]) is None
    for name in ("table_ii_classifiers.csv", "table_iii_svm_grid.csv",
                 "seed000_classifiers.png"):
        assert (out / name).stat().st_size > 0
    # the number of errors in the file is what the dataset holds
    _, recs = read_dataset(data)
    n_err = sum(int(np.sum(r.raw.annotations.description == "flight/error")) for r in recs)
    errp_rows = [r for r in rows if r["detector"] == "errp" and r["cv"] == "stratified"
                 and r["accuracy"] is not None]
    assert all(r["n_epochs"] == 28 for r in errp_rows) and 0 < n_err < 28


def test_data_simulate_snr_reaches_the_simulated_people(tmp_path):
    """--snr is the simulator's own scale: the description records it, and the error
    epochs' average (seed 001's ErrP at Cz, 0.15-0.7 s) grows with it."""
    from neurocoach.eeg.simulate_seed001 import seed001_epochs

    gaps = {}
    for snr in ("1", "8"):
        out = tmp_path / f"snr{snr}"
        res = runner.invoke(data_app, ["--paradigm", "seed001", "--subjects", "1",
                                       "--sessions", "1", "--runs", "1", "--format", "fif",
                                       "--snr", snr, "--out", str(out)])
        assert res.exit_code == 0, res.output
        desc = json.loads((out / "neurocoach_dataset.json").read_text())
        assert desc["simulator"][0]["snr"] == float(snr)
        _, recs = read_dataset(out)
        X, y, t0 = seed001_epochs(recs[0].raw, picks=["Cz"])
        t = t0 + np.arange(X.shape[-1]) / 256.0
        erp = X[y != 2, 0].mean(0)[(t >= 0.15) & (t <= 0.7)]
        gaps[snr] = float(np.ptp(erp))
    assert gaps["8"] > 2 * gaps["1"], gaps  # measured: 3.4 times (seed 0)
