"""``neurocoach decode benchmark``: the seeds' decoding protocols on a dataset.

Seed 000 (``--paradigm seed000``): 5-fold stratified CV of every Table II pair
(detectors ERD/ERS and ErrP; features db4 wavelet-energy shares "WC" and AAR(7);
LDA, QDA, feed-forward and cascade-forward nets, naive Bayes, the seed's chosen SVM),
the Table III SVM grid, Table IV's sensitivity/specificity, and ours (log wavelet
energies + RBF SVM; 1-10 Hz waveform + shrinkage LDA; xDAWN + tangent space + LR),
leave-one-subject-out where there are several subjects, and a label-permutation test.

Seed 001 (``--paradigm seed001``): notch, causal 0.5-10 Hz Butterworth and CAR on the
recording; epochs; the 15 bipolar derivations; samples 0.15-0.7 s at 64 Hz; 10-fold
CV per participant of AdaBoost over functional trees (the seed's), shrinkage LDA,
linear SVM and xDAWN + tangent space + LR, five classes (``errp5``) and error vs
correct (``errp``); 5x5 confusion matrices and the seed's derived accuracies; a
frontal-electrode control that shows what the eye-movement artifact alone gives;
figures of grand averages at Cz with per-time-point ANOVA, topographies, and
accuracy against the simulator's SNR.

Leakage: steps that learn nothing from data (CAR, fixed filters, bipolar
derivations, windows, wavelet and AAR features) are computed once before the folds;
everything that learns (scalers, xDAWN, seed 001's ANOVA channel choice, ocular ICA in
the ``errp`` paradigm, classifiers) sits inside the pipeline that
:func:`neurocoach.eeg.evaluation.cross_validate` refits on every training fold.
"""

from __future__ import annotations

import csv
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from neurocoach._validate import InputError, check_int, check_option
from neurocoach.eeg import detectors as det
from neurocoach.eeg.channel_selection import (
    SEED001_CANDIDATE_PAIRS,
    AnovaChannelSelector,
)
from neurocoach.eeg.decoders import (
    SVM_GRID,
    make_classifier,
    make_svm_grid_search,
    make_xdawn_ts_lr,
    svm_from_grid,
)
from neurocoach.eeg.erp_features import TimeWindowSamples
from neurocoach.eeg.evaluation import cross_validate, permutation_test
from neurocoach.eeg.features import AARFeatures, WaveletEnergy
from neurocoach.eeg.filters import Bandpass, bandpass_raw, notch_raw, resample_raw
from neurocoach.eeg.io.dataset import read_dataset, simulate_dataset
from neurocoach.eeg.montages import (
    SEED001_BIPOLAR_PAIRS,
    BipolarMontage,
    channel_indices,
)
from neurocoach.eeg.preprocess import TimeWindow, chebyshev_bandpass_sos
from neurocoach.eeg.simulate import DEFAULT_PARAMS, SEED000_CHANNELS, raw_to_trials
from neurocoach.eeg.simulate_seed001 import (
    SEED001_CLASS_NAMES,
    SEED001_EVENT_LABELS,
    seed001_epochs,
)
from neurocoach.experiments.decode.errp import (
    N_SPLITS,
    run_errp,
    simulated_errp_recordings,
)
from neurocoach.experiments.decode.reported import (
    SEED000_DECODING,
    SEED001_DECODING,
    derived_accuracies,
)
from neurocoach.experiments.decode.rows import (
    N_PERMUTATIONS,
    SIZES,
    check_like_first,
    cv_row,
    result_row,
    write_csv,
)
from neurocoach.report import decode_figures
from neurocoach.store.run_dir import versions, write_json_exclusive

__all__ = ["BENCHMARK_FILE", "PARADIGMS", "PRESETS", "BenchmarkConfig", "run_benchmark"]

logger = logging.getLogger(__name__)

BENCHMARK_FILE = "benchmark.json"
PARADIGMS: tuple[str, ...] = ("seed000", "seed001", "errp")
"""``errp``: error vs correct on any recording with ``'correct'``/``'error'``
annotations (the public ErrP datasets, yours): :mod:`neurocoach.experiments.decode.errp`."""
_SNRS = (0.5, 1.0, 2.0, 4.0)


# ---------------------------------------------------------------------------------------
# seed 000
# ---------------------------------------------------------------------------------------


def _seed000_data(recordings) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    trials, errp, subj, sess = [], [], [], []
    for rec in recordings:
        raw = rec.raw
        missing = [c for c in SEED000_CHANNELS if c not in raw.ch_names]
        if missing:
            raise InputError(f"recording sub-{rec.subject} ses-{rec.session}: channel "
                             f"{missing[0]} is missing; seed 000 needs {SEED000_CHANNELS}.")
        if abs(raw.info["sfreq"] - DEFAULT_PARAMS.sfreq_hz) > 1e-6:
            raise InputError(f"recording sub-{rec.subject} ses-{rec.session}: sampling rate "
                             f"{raw.info['sfreq']:g} Hz; seed 000's protocol needs 200 Hz "
                             "(resample it first).")
        x, erd, e = raw_to_trials(raw, DEFAULT_PARAMS)
        if x.shape[0] == 0:
            raise InputError(f"recording sub-{rec.subject} ses-{rec.session}: no 'fixation' "
                             "annotation; it is not a seed-000 recording.")
        trials.append(x)
        errp.append(e)
        subj += [rec.subject] * x.shape[0]
        sess += [f"{rec.subject}/{rec.session}"] * x.shape[0]
    return (np.concatenate(trials), np.concatenate(errp), np.asarray(subj), np.asarray(sess))


def _errp_band_effect() -> dict:
    """Share of the default ErrP template's energy (at Cz) each band keeps."""
    import scipy.signal

    fs = DEFAULT_PARAMS.sfreq_hz
    t = np.arange(int(2 * fs)) / fs
    p = DEFAULT_PARAMS
    wave = sum(a * np.exp(-0.5 * ((t - 0.5 - lat) / w) ** 2) for lat, a, w in zip(
        p.errp_latencies_s, p.errp_amplitudes_uv, p.errp_widths_s, strict=True))
    out = {}
    for name, band in (("8-30 Hz (seed 000)", (8.0, 30.0)), ("1-10 Hz (ours)", (1.0, 10.0))):
        y = scipy.signal.sosfilt(chebyshev_bandpass_sos(*band, fs), wave)
        out[name] = float(np.sum(y**2) / np.sum(wave**2))
    return out


#: Seed 000's Table II classifiers ("svm": the seed's kernel for each detector).
_TABLE_II_CLASSIFIERS = ("lda", "qda", "ff_bpnn", "cf_bpnn", "naive_bayes", "svm")


def _run_seed000(recordings, size: str, rng: np.random.Generator, out: Path,
                 advance: Callable[[int], None], on_total: Callable[[int], None]) -> dict:
    from sklearn.pipeline import Pipeline

    n_grid = sum(len(axes["C"]) * len(axes["sigma" if kernel == "rbf" else "degree"])
                 for kernel, axes in SVM_GRID.items())
    # 2 detectors x 2 features x (Table II's classifiers, the grid, the nested search);
    # our three detectors; the permutation test
    on_total(4 * (len(_TABLE_II_CLASSIFIERS) + n_grid + 1) + 3 + 1)

    trials, errp, subj, sess = _seed000_data(recordings)
    X_erd, y_erd = det.erd_epochs(trials)
    X_errp, y_errp = det.errp_epochs(trials, errp)
    g_erd = np.r_[subj, subj]
    t0 = time.perf_counter()
    feats = {}
    for detector, X, front in (("erd", X_erd, det.make_erd_detector()),
                               ("errp", X_errp, det.make_errp_detector())):
        pre = Pipeline(front.steps[:-3]).fit(X)  # car, bandpass, pick, [window]
        Z = pre.transform(X)
        feats[(detector, "wc")] = WaveletEnergy().fit_transform(Z)
        feats[(detector, "aar")] = AARFeatures().fit_transform(Z)
    feature_s = time.perf_counter() - t0
    labels = {"erd": y_erd, "errp": y_errp}
    seed_svm = {"erd": ("svm_rbf", {"C": 0.5, "sigma": 0.75}),
                "errp": ("svm_poly", {"C": 1.0, "degree": 3})}
    rows, grid = [], []
    for (detector, feature), F in feats.items():
        y = labels[detector]
        for clf in _TABLE_II_CLASSIFIERS:
            name, kw = seed_svm[detector] if clf == "svm" else (clf, {})
            # the seed's kernels as written: svm_poly is (x.x' + 1)^3, gamma 1 (the loop's
            # ErrP detector scales it: gamma 1/n_features, "poly SVM (g 1/n)")
            rows.append(cv_row(detector, feature, name if clf != "svm" else f"{name} (seed's)",
                                make_classifier(name, **kw), F, y, rng, n_splits=5,
                                source="seed000 Table II pair"))
            advance(1)
        for kernel, axes in SVM_GRID.items():
            pname = "sigma" if kernel == "rbf" else "degree"
            for C in axes["C"]:
                for v in axes[pname]:
                    res = cross_validate(svm_from_grid(kernel, C, v), F, y, n_splits=5,
                                         rng=np.random.default_rng(rng.integers(2**31)),
                                         bootstrap=False)
                    grid.append({"detector": detector, "feature": feature, "kernel": kernel,
                                 "C": C, pname: v, "accuracy": res.accuracy,
                                 "balanced_accuracy": res.balanced_accuracy})
                    advance(1)
        rows.append(cv_row(detector, feature, "svm (Table III grid, nested CV)",
                            make_svm_grid_search(random_state=int(rng.integers(2**31))),
                            F, y, rng, n_splits=5, source="seed000 grid, nested CV"))
        advance(1)
    # ours
    ours = [("erd", "db4 log energy D3-D4", "svm_rbf", det.make_erd_detector(**det.ERD_VARIANT),
             X_erd, y_erd, g_erd),
            ("errp", "1-10 Hz waveform bins", "lda_shrinkage", det.make_errp_detector_ours(),
             X_errp, y_errp, subj),
            ("errp", "xDAWN covariances + tangent space", "xdawn_ts_lr",
             Pipeline([("band", Bandpass(1.0, 10.0, 200.0, kind="cheby1", order=5)),
                       ("window", TimeWindow(*det.errp_window()))] + make_xdawn_ts_lr(2).steps),
             X_errp, y_errp, subj)]
    for detector, feature, clf, pipe, X, y, groups in ours:
        res = cross_validate(pipe, X, y, n_splits=5,
                             rng=np.random.default_rng(rng.integers(2**31)))
        rows.append(result_row(detector, feature, clf, res, source="ours"))
        if np.unique(groups).size >= 2:
            res = cross_validate(pipe, X, y, cv="subject", groups=groups,
                                 rng=np.random.default_rng(rng.integers(2**31)))
            rows.append(result_row(detector, feature, clf, res,
                                   source="ours, leave-one-subject-out"))
        advance(1)
    perm = permutation_test(ours[1][3], X_errp, y_errp, n_permutations=N_PERMUTATIONS[size],
                            rng=np.random.default_rng(rng.integers(2**31)))
    advance(1)
    write_csv(out / "table_ii_classifiers.csv", rows,
               ["detector", "feature", "classifier", "source", "cv", "accuracy",
                "balanced_accuracy", "auc", "sensitivity", "specificity"])
    write_csv(out / "table_iii_svm_grid.csv", grid,
               ["detector", "feature", "kernel", "C", "sigma", "degree", "accuracy",
                "balanced_accuracy"])
    decode_figures.seed000_classifiers(out, rows, SEED000_DECODING)
    return {
        "n_trials": int(trials.shape[0]), "n_subjects": int(np.unique(subj).size),
        "n_sessions": int(np.unique(sess).size),
        "tables": {"classifiers": rows, "svm_grid": grid, "permutation_errp_ours": perm,
                   "errp_band_energy_kept": _errp_band_effect()},
        "timing": {"features_s": feature_s,
                   "features_per_trial_ms": 1e3 * feature_s / trials.shape[0]},
        "seed_reported": SEED000_DECODING,
    }


# ---------------------------------------------------------------------------------------
# seed 001
# ---------------------------------------------------------------------------------------


def _prepare_seed001(raw):
    """Notch, causal 0.5-10 Hz Butterworth, CAR; returns a filtered copy."""
    line = raw.info.get("line_freq") or 50.0
    if raw.info["sfreq"] % 64:  # the 64 Hz feature rate needs an integer ratio
        logger.info("resampling %g Hz to 256 Hz for the 64 Hz features", raw.info["sfreq"])
        raw = resample_raw(raw, 256.0)
    x = notch_raw(raw, line)
    x = bandpass_raw(x, 0.5, 10.0, causal=True, order=4)
    x.set_eeg_reference("average", projection=False, verbose="error")
    return x


def _seed001_epochs(recordings):
    import mne

    Xs, ys, subj, chans, t0, sfreq = [], [], [], None, None, None
    for rec in recordings:
        if not set(SEED001_EVENT_LABELS.values()) & set(rec.raw.annotations.description):
            raise InputError(f"recording sub-{rec.subject} ses-{rec.session}: none of the "
                             f"seed-001 labels {sorted(SEED001_EVENT_LABELS.values())}.")
        raw = _prepare_seed001(rec.raw)
        X, y, t0 = seed001_epochs(raw)
        names = [raw.ch_names[i] for i in mne.pick_types(raw.info, eeg=True)]
        if chans is None:
            chans, sfreq = names, raw.info["sfreq"]
        check_like_first(f"recording sub-{rec.subject} ses-{rec.session}",
                         raw.info["sfreq"], names, sfreq, chans)
        Xs.append(X)
        ys.append(y)
        subj += [rec.subject] * len(y)
    X = np.concatenate(Xs)
    bip = BipolarMontage(chans, SEED001_BIPOLAR_PAIRS).fit(X)
    return X, bip.transform(X), np.concatenate(ys), np.asarray(subj), chans, t0, sfreq


def _candidate_bipolar(X: np.ndarray, chans: list[str]) -> np.ndarray | None:
    """The 33 candidate derivations the ANOVA chooses from, or None when an electrode
    of theirs is missing (that row is then left out, and logged)."""
    missing = sorted({c for pair in SEED001_CANDIDATE_PAIRS for c in pair} - set(chans))
    if missing:
        logger.warning("ANOVA channel choice left out: electrodes %s missing", missing)
        return None
    return BipolarMontage(chans, SEED001_CANDIDATE_PAIRS).fit(X).transform(X)


def _run_seed001(recordings, size: str, rng: np.random.Generator, out: Path,
                 advance: Callable[[int], None], on_total: Callable[[int], None],
                 rng_seed: int, snr_curve: bool) -> dict:
    from sklearn.pipeline import Pipeline

    X_all, X_bip, y, subj, chans, t0, fs = _seed001_epochs(recordings)
    X_cand = _candidate_bipolar(X_all, chans)
    # per participant 2 tasks x the candidates (5, and the ANOVA choice); perm; SNR curve
    on_total(np.unique(subj).size * 2 * (5 + (X_cand is not None)) + 1
             + (len(_SNRS) if snr_curve else 0))
    t_start = time.perf_counter()
    tws = TimeWindowSamples(fs, t0).fit(X_bip)
    F = tws.transform(X_bip)
    frontal = channel_indices(chans, ["Fp1", "Fp2", "F7", "F8"])
    F_front = TimeWindowSamples(fs, t0).fit_transform(X_all[:, frontal])
    feature_s = time.perf_counter() - t_start
    start, stop = tws.start_, tws.stop_
    rows, confusion, derived = [], {}, {}
    binary_y = (y != 2).astype(int)  # 1 = error
    for p, participant in enumerate(np.unique(subj)):
        m = subj == participant
        label = f"P{p + 1} (sub-{participant})"
        for task, yy in (("errp5", y[m]), ("errp", binary_y[m])):
            cands = [("bipolar 0.15-0.7 s @64 Hz", "adaboost_ft",
                      make_classifier("adaboost_ft"), F[m]),
                     ("bipolar 0.15-0.7 s @64 Hz", "lda_shrinkage",
                      make_classifier("lda_shrinkage"), F[m]),
                     ("bipolar 0.15-0.7 s @64 Hz", "svm_linear",
                      make_classifier("svm_linear", C=0.01), F[m]),
                     ("bipolar xDAWN covariances + tangent space", "xdawn_ts_lr",
                      Pipeline([("window", TimeWindow(start, stop))]
                               + make_xdawn_ts_lr(2).steps), X_bip[m]),
                     ("frontal Fp1/Fp2/F7/F8 (eye-movement control)", "lda_shrinkage",
                      make_classifier("lda_shrinkage"), F_front[m])]
            if X_cand is not None:  # the seed's ANOVA channel choice, refitted per fold
                cands.append(("ANOVA-chosen 15 of 33 bipolar (in folds) 0.15-0.7 s @64 Hz",
                              "lda_shrinkage",
                              Pipeline([("anova", AnovaChannelSelector(15, start, stop)),
                                        ("window", TimeWindowSamples(fs, t0))]
                                       + make_classifier("lda_shrinkage").steps),
                              X_cand[m]))
            for feature, clf, est, Z in cands:
                row = cv_row(task, feature, clf, est, Z, yy, rng, n_splits=10,
                              participant=label,
                              source="seed001 pair" if clf == "adaboost_ft" and
                              "bipolar 0.15" in feature else "ours")
                rows.append(row)
                if task == "errp5" and clf == "adaboost_ft" and row["accuracy"] is not None:
                    frac = (np.asarray(row["confusion_percent"]) / 100.0).tolist()
                    confusion[label] = frac
                    derived[label] = derived_accuracies(frac)
                advance(1)
    if np.unique(subj).size >= 2:
        pipe = Pipeline([("window", TimeWindow(start, stop))] + make_xdawn_ts_lr(2).steps)
        res = cross_validate(pipe, X_bip, binary_y, cv="subject", groups=subj,
                             rng=np.random.default_rng(rng.integers(2**31)))
        rows.append(result_row("errp", "bipolar xDAWN covariances + tangent space", "xdawn_ts_lr",
                               res, participant="all", source="ours, leave-one-subject-out"))
    m0 = subj == np.unique(subj)[0]
    perm = permutation_test(make_classifier("lda_shrinkage"), F[m0], binary_y[m0],
                            n_permutations=N_PERMUTATIONS[size], n_splits=10,
                            rng=np.random.default_rng(rng.integers(2**31)))
    advance(1)
    write_csv(out / "seed001_classifiers.csv", rows,
               ["participant", "detector", "feature", "classifier", "source", "accuracy",
                "balanced_accuracy", "auc", "sensitivity", "specificity"])
    with open(out / "seed001_confusion.csv", "x", newline="") as handle:
        w = csv.writer(handle)
        w.writerow(["participant", "true"] + list(SEED001_CLASS_NAMES))
        for label, mat in confusion.items():
            for name, r in zip(SEED001_CLASS_NAMES, mat, strict=True):
                w.writerow([label, name] + [f"{v:.4f}" for v in r])
    figures = _seed001_figures(out, recordings, confusion)
    snr = _snr_curve(rng_seed, size, advance) if snr_curve else None
    if snr is not None:
        decode_figures.accuracy_vs_snr(out, snr)
    return {
        "n_trials": int(y.size), "n_subjects": int(np.unique(subj).size),
        "tables": {"classifiers": rows, "confusion": confusion, "derived": derived,
                   "permutation_errp_lda": perm, "accuracy_vs_snr": snr},
        "figures": figures,
        "timing": {"features_s": feature_s, "features_per_trial_ms": 1e3 * feature_s / y.size},
        "seed_reported": SEED001_DECODING,
    }


def _snr_curve(rng_seed: int, size: str, advance: Callable[[int], None]) -> list[dict]:
    """Binary error-vs-correct accuracy of shrinkage LDA against the simulator's SNR."""
    runs = 2 if size == "small" else 6
    out = []
    for snr in _SNRS:
        recs = simulate_dataset("seed001", 1, rng_seed + 1, n_sessions=1,
                                runs_per_session=runs, snr=snr)
        _, X_bip, y, _, _, t0, fs = _seed001_epochs(recs)
        F = TimeWindowSamples(fs, t0).fit_transform(X_bip)
        yb = (y != 2).astype(int)
        res = cross_validate(make_classifier("lda_shrinkage"), F, yb, n_splits=10,
                             rng=np.random.default_rng(rng_seed))
        out.append({"snr": snr, "accuracy": res.accuracy,
                    "balanced_accuracy": res.balanced_accuracy, "auc": res.auc,
                    "ci95_balanced_accuracy": list(res.ci95_balanced_accuracy)})
        advance(1)
    return out


def _seed001_figures(out: Path, recordings, confusion: dict) -> list[str]:
    """The per-subject epochs the seed-001 figures draw, then the figures."""
    per_subject = []
    for s in sorted({r.subject for r in recordings}):
        raws = [_prepare_seed001(r.raw) for r in recordings if r.subject == s]
        parts = [seed001_epochs(r, picks=["Cz"]) for r in raws]
        y = np.concatenate([p[1] for p in parts])
        cz = np.concatenate([p[0] for p in parts])[:, 0] * 1e6
        entry = {"cz_uv": cz, "y": y,
                 "t_s": parts[0][2] + np.arange(cz.shape[1]) / raws[0].info["sfreq"]}
        if not per_subject:  # the topographies draw the first subject
            entry |= {"info": raws[0].info,
                      "epochs_v": np.concatenate([seed001_epochs(r)[0] for r in raws])}
        per_subject.append(entry)
    return decode_figures.seed001_erps(out, per_subject, confusion, SEED001_CLASS_NAMES)


# ---------------------------------------------------------------------------------------
# entry point
# ---------------------------------------------------------------------------------------


def _errp(recordings, config, rng, out, advance, on_total, rng_seed):
    return run_errp(recordings, config.size, rng, out, advance, on_total), {
        "scheme": "stratified k-fold per subject", "n_splits": N_SPLITS,
        "also": "leave-one-subject-out for xDAWN+TS+LR"}


def _seed000(recordings, config, rng, out, advance, on_total, rng_seed):
    return _run_seed000(recordings, config.size, rng, out, advance, on_total), {
        "scheme": "stratified k-fold", "n_splits": 5, "also": "leave-one-subject-out for ours"}


def _seed001(recordings, config, rng, out, advance, on_total, rng_seed):
    snr_curve = config.snr_curve and config.data is None
    return _run_seed001(recordings, config.size, rng, out, advance, on_total, rng_seed,
                        snr_curve), {
        "scheme": "stratified k-fold per participant", "n_splits": 10,
        "also": "leave-one-subject-out for xDAWN+TS+LR"}


#: Paradigm -> its protocol: (recordings, config, rng, run_dir, advance, on_total,
#: rng_seed) -> (the body of ``benchmark.json``, its ``cv`` entry); ``on_total`` is called
#: once, when the protocol knows how many evaluations it will make.
_PROTOCOLS = {"seed000": _seed000, "seed001": _seed001, "errp": _errp}


@dataclass(frozen=True)
class BenchmarkConfig:
    """Every parameter of a decoding benchmark.

    Parameters
    ----------
    paradigm : {"seed000", "seed001", "errp"}
        The protocol (:data:`PARADIGMS`).
    size : {"small", "paper"}
        Simulated dataset size when ``data`` is None (:data:`PRESETS`).
    data : str or None
        A directory :func:`neurocoach.eeg.io.read_dataset` reads; None simulates one.
    snr_curve : bool
        Seed 001 on simulated data only: also simulate the accuracy-against-SNR curve.
    """

    paradigm: str
    size: str = "small"
    data: str | None = None
    snr_curve: bool = True

    def __post_init__(self) -> None:
        check_option("paradigm", self.paradigm, PARADIGMS)
        check_option("size", self.size, tuple(PRESETS))
        if self.data is not None and not Path(self.data).is_dir():
            raise InputError(f"data {self.data}: not a directory of recordings.",
                             parameter="data")

    @classmethod
    def preset(cls, size: str, **overrides: Any) -> BenchmarkConfig:
        """The ``small`` or ``paper`` benchmark, with ``overrides`` applied."""
        check_option("size", size, tuple(PRESETS))
        return cls(**{**PRESETS[size], "size": size, **overrides})

    @property
    def dataset(self) -> dict[str, int]:
        """The simulated dataset's dimensions
        (:data:`~neurocoach.experiments.decode.rows.SIZES`)."""
        return dict(SIZES[self.paradigm if self.paradigm != "errp" else "seed001"][self.size])


PRESETS: dict[str, dict[str, Any]] = {"small": {}, "paper": {}}
"""The two sizes: the simulated datasets of
:data:`~neurocoach.experiments.decode.rows.SIZES` and the permutation counts of
:data:`~neurocoach.experiments.decode.rows.N_PERMUTATIONS` follow ``size``."""


def run_benchmark(config: BenchmarkConfig, run_dir: Path, *, rng_seed: int = 0,
                  advance: Callable[[int], None] | None = None,
                  on_total: Callable[[int], None] | None = None) -> dict:
    """Run a seed's decoding protocol and write ``benchmark.json``, CSVs and figures.

    Parameters
    ----------
    config : BenchmarkConfig
    run_dir : Path
        An existing empty directory (:func:`~neurocoach.store.run_dir.new_run_dir`).
    rng_seed : int
        Seeds the simulation, the fold shuffles and the permutations.
    advance, on_total : callable, optional
        Progress: ``on_total(n)`` once the data is read and the number of evaluations
        known, ``advance(k)`` as ``k`` of them finish.

    Returns
    -------
    dict
        The contents of ``benchmark.json``.
    """
    rng_seed = check_int("rng_seed", rng_seed, min_value=0)
    advance = advance or (lambda k: None)
    on_total = on_total or (lambda n: None)
    paradigm, size, data, out = config.paradigm, config.size, config.data, Path(run_dir)
    described = config.dataset
    if data is not None:
        found, recordings = read_dataset(data)
        if found is not None and found != paradigm and paradigm != "errp":
            raise InputError(f"data {data} holds a {found} dataset; run it with "
                             f"paradigm {found} (or errp for error vs correct).",
                             parameter="data")
        described = {"data": str(data)}
    elif paradigm == "errp":
        recordings = simulated_errp_recordings(size, rng_seed)
        described = described | {"simulated": "seed001 observers, error vs correct"}
    else:
        recordings = simulate_dataset(paradigm, rng_seed=rng_seed, **described)
    rng = np.random.default_rng(rng_seed)
    t0 = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):  # many small fits: 1 thread is faster
        body, cv = _PROTOCOLS[paradigm](recordings, config, rng, out, advance, on_total,
                                        rng_seed)
    extra = {}
    for name in ("pyriemann", "mne-bids", "skops", "edfio", "pybv", "pyxdf"):
        try:
            extra[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            extra[name] = "not installed"
    result = {"paradigm": paradigm, "size": size if data is None else None,
              "cv": cv, "rng_seed": rng_seed, "config": described,
              "versions": versions() | extra, "wall_s": time.perf_counter() - t0, **body}
    write_json_exclusive(out / BENCHMARK_FILE, result)
    return result

