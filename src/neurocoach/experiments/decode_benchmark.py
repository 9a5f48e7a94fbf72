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
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

from neurocoach._validate import InputError, check_int, check_option
from neurocoach.experiments.decode_reported import (
    SEED000_DECODING,
    SEED001_DECODING,
    derived_accuracies,
)

__all__ = ["SIZES", "PARADIGMS", "BENCHMARK_FILE", "run_benchmark"]

logger = logging.getLogger(__name__)

BENCHMARK_FILE = "benchmark.json"
SIZES = {
    "seed000": {"small": {"n_subjects": 2, "n_sessions": 2, "trials_per_session": 60},
                "paper": {"n_subjects": 10, "n_sessions": 36, "trials_per_session": 50}},
    "seed001": {"small": {"n_subjects": 2, "n_sessions": 2, "runs_per_session": 2},
                "paper": {"n_subjects": 2, "n_sessions": 2, "runs_per_session": 6}},
}
"""Dataset sizes: ``paper`` is the seeds' scale (seed 000: 18,000 trials; seed 001:
two participants, 600 movements each, here split into two sessions)."""
PARADIGMS: tuple[str, ...] = ("seed000", "seed001", "errp")
"""``errp``: error vs correct on any recording with ``'correct'``/``'error'``
annotations (the public ErrP datasets, yours): :mod:`neurocoach.experiments.decode_errp`."""
_N_PERM = {"small": 10, "paper": 50}
_SNRS = (0.5, 1.0, 2.0, 4.0)


def _row(detector: str, feature: str, classifier: str, res, **extra) -> dict:
    binary = res.auc is not None or res.sensitivity is not None
    return {"detector": detector, "feature": feature, "classifier": classifier,
            "accuracy": res.accuracy, "balanced_accuracy": res.balanced_accuracy,
            "auc": res.auc if binary else None,
            "sensitivity": res.sensitivity if binary else None,
            "specificity": res.specificity if binary else None,
            "ci95": list(res.ci95), "ci95_balanced_accuracy": list(res.ci95_balanced_accuracy),
            "ci95_auc": None if res.ci95_auc is None else list(res.ci95_auc),
            "cv": res.cv, "n_splits": res.n_splits, "n_epochs": res.n_epochs,
            "confusion_percent": res.confusion, **extra}


def _cv_row(detector: str, feature: str, classifier: str, est, X, y, rng, **kw) -> dict:
    """Cross-validate and make a row; a decoder that cannot be fitted on these data
    (e.g. plain LDA with fewer trials than features: singular covariance) gives a row
    with ``error`` and no numbers, so nothing is dropped silently."""
    from neurocoach.eeg.evaluation import cross_validate

    extra = {k: kw.pop(k) for k in ("source", "participant") if k in kw}
    try:
        res = cross_validate(est, X, y, rng=np.random.default_rng(rng.integers(2**31)), **kw)
    except np.linalg.LinAlgError as err:
        logger.warning("%s / %s / %s: %s", detector, feature, classifier, err)
        return {"detector": detector, "feature": feature, "classifier": classifier,
                "accuracy": None, "balanced_accuracy": None, "auc": None,
                "sensitivity": None, "specificity": None, "ci95": None,
                "cv": kw.get("cv", "stratified"), "error": str(err).splitlines()[0], **extra}
    return _row(detector, feature, classifier, res, **extra)


def _write_csv(path: Path, rows: list[dict], keys: list[str]) -> None:
    with open(path, "x", newline="") as handle:
        w = csv.DictWriter(handle, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.4f}" if isinstance(v, float) else v) for k, v in r.items()})


# ---------------------------------------------------------------------------------------
# seed 000
# ---------------------------------------------------------------------------------------


def _seed000_data(recordings) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    from neurocoach.eeg.simulate import DEFAULT_PARAMS, SEED000_CHANNELS, raw_to_trials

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

    from neurocoach.eeg.preprocess import chebyshev_bandpass_sos
    from neurocoach.eeg.simulate import DEFAULT_PARAMS as P

    fs = P.sfreq_hz
    t = np.arange(int(2 * fs)) / fs
    wave = sum(a * np.exp(-0.5 * ((t - 0.5 - lat) / w) ** 2) for lat, a, w in zip(
        P.errp_latencies_s, P.errp_amplitudes_uv, P.errp_widths_s, strict=True))
    out = {}
    for name, band in (("8-30 Hz (seed 000)", (8.0, 30.0)), ("1-10 Hz (ours)", (1.0, 10.0))):
        y = scipy.signal.sosfilt(chebyshev_bandpass_sos(*band, fs), wave)
        out[name] = float(np.sum(y**2) / np.sum(wave**2))
    return out


def _run_seed000(recordings, size: str, rng: np.random.Generator, out: Path,
                 advance: Callable[[int], None]) -> dict:
    from sklearn.pipeline import Pipeline

    from neurocoach.eeg import detectors as det
    from neurocoach.eeg.decoders import (
        SVM_GRID,
        make_classifier,
        make_svm_grid_search,
        make_xdawn_ts_lr,
        svm_from_grid,
    )
    from neurocoach.eeg.evaluation import cross_validate, permutation_test
    from neurocoach.eeg.features import AARFeatures, WaveletEnergy
    from neurocoach.eeg.filters import Bandpass
    from neurocoach.eeg.preprocess import TimeWindow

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
        for clf in ("lda", "qda", "ff_bpnn", "cf_bpnn", "naive_bayes", "svm"):
            name, kw = seed_svm[detector] if clf == "svm" else (clf, {})
            rows.append(_cv_row(detector, feature, name if clf != "svm" else f"{name} (seed's)",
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
        rows.append(_cv_row(detector, feature, "svm (Table III grid, nested CV)",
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
        rows.append(_row(detector, feature, clf, res, source="ours"))
        if np.unique(groups).size >= 2:
            res = cross_validate(pipe, X, y, cv="subject", groups=groups,
                                 rng=np.random.default_rng(rng.integers(2**31)))
            rows.append(_row(detector, feature, clf, res, source="ours, leave-one-subject-out"))
        advance(1)
    perm = permutation_test(ours[1][3], X_errp, y_errp, n_permutations=_N_PERM[size],
                            rng=np.random.default_rng(rng.integers(2**31)))
    advance(1)
    _write_csv(out / "table_ii_classifiers.csv", rows,
               ["detector", "feature", "classifier", "source", "cv", "accuracy",
                "balanced_accuracy", "auc", "sensitivity", "specificity"])
    _write_csv(out / "table_iii_svm_grid.csv", grid,
               ["detector", "feature", "kernel", "C", "sigma", "degree", "accuracy",
                "balanced_accuracy"])
    _seed000_figures(out, rows, grid)
    return {
        "n_trials": int(trials.shape[0]), "n_subjects": int(np.unique(subj).size),
        "n_sessions": int(np.unique(sess).size),
        "tables": {"classifiers": rows, "svm_grid": grid, "permutation_errp_ours": perm,
                   "errp_band_energy_kept": _errp_band_effect()},
        "timing": {"features_s": feature_s,
                   "features_per_trial_ms": 1e3 * feature_s / trials.shape[0]},
        "seed_reported": SEED000_DECODING,
    }


def _seed000_figures(out: Path, rows: list[dict], grid: list[dict]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, detector in zip(axes, ("erd", "errp"), strict=True):
        sel = [r for r in rows if r["detector"] == detector and r["cv"] == "stratified"
               and r["accuracy"] is not None]
        names = [f"{r['classifier']}\n{r['feature']}"[:28] for r in sel]
        acc = [r["accuracy"] for r in sel]
        err = np.array([[a - r["ci95"][0], r["ci95"][1] - a] for a, r in zip(acc, sel,
                                                                              strict=True)]).T
        ax.barh(range(len(sel)), acc, xerr=err, color="tab:blue")
        ax.set_yticks(range(len(sel)), names, fontsize=6)
        ax.axvline(0.5, color="k", lw=0.8, ls="--")
        ax.set_title(f"{detector}: 5-fold accuracy (95 % CI)")
        ax.set_xlim(0, 1)
    fig.tight_layout()
    fig.savefig(out / "seed000_classifiers.png", dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# seed 001
# ---------------------------------------------------------------------------------------


def _prepare_seed001(raw):
    """Notch, causal 0.5-10 Hz Butterworth, CAR; returns a filtered copy."""
    from neurocoach.eeg.filters import bandpass_raw, notch_raw

    from neurocoach.eeg.filters import resample_raw

    line = raw.info.get("line_freq") or 50.0
    if raw.info["sfreq"] % 64:  # the 64 Hz feature rate needs an integer ratio
        logger.info("resampling %g Hz to 256 Hz for the 64 Hz features", raw.info["sfreq"])
        raw = resample_raw(raw, 256.0)
    x = notch_raw(raw, line)
    x = bandpass_raw(x, 0.5, 10.0, causal=True, order=4)
    x.set_eeg_reference("average", projection=False, verbose="error")
    return x


def check_like_first(source: str, sfreq_hz: float, channels: list[str],
                     first_sfreq_hz: float, first_channels: list[str]) -> None:
    """Refuse a recording whose rate or channels differ from the dataset's first one."""
    if sfreq_hz != first_sfreq_hz:
        raise InputError(f"{source} is at {sfreq_hz:g} Hz, the first recording at "
                         f"{first_sfreq_hz:g} Hz; resample the recordings to one rate.")
    if channels != first_channels:
        raise InputError(f"{source} has channels {channels}; the first recording had "
                         f"{first_channels}: give recordings with one channel set.")


def _seed001_epochs(recordings):
    import mne

    from neurocoach.eeg.montages import SEED001_BIPOLAR_PAIRS, BipolarMontage
    from neurocoach.eeg.simulate_seed001 import SEED001_EVENT_LABELS, seed001_epochs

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
    from neurocoach.eeg.channel_selection import SEED001_CANDIDATE_PAIRS
    from neurocoach.eeg.montages import BipolarMontage

    missing = sorted({c for pair in SEED001_CANDIDATE_PAIRS for c in pair} - set(chans))
    if missing:
        logger.warning("ANOVA channel choice left out: electrodes %s missing", missing)
        return None
    return BipolarMontage(chans, SEED001_CANDIDATE_PAIRS).fit(X).transform(X)


def _run_seed001(recordings, size: str, rng: np.random.Generator, out: Path,
                 advance: Callable[[int], None], rng_seed: int, snr_curve: bool) -> dict:
    from sklearn.pipeline import Pipeline

    from neurocoach.eeg.channel_selection import AnovaChannelSelector
    from neurocoach.eeg.decoders import make_classifier, make_xdawn_ts_lr
    from neurocoach.eeg.erp_features import TimeWindowSamples
    from neurocoach.eeg.evaluation import cross_validate, permutation_test
    from neurocoach.eeg.montages import channel_indices
    from neurocoach.eeg.preprocess import TimeWindow
    from neurocoach.eeg.simulate_seed001 import SEED001_CLASS_NAMES

    X_all, X_bip, y, subj, chans, t0, fs = _seed001_epochs(recordings)
    X_cand = _candidate_bipolar(X_all, chans)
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
                row = _cv_row(task, feature, clf, est, Z, yy, rng, n_splits=10,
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
        rows.append(_row("errp", "bipolar xDAWN covariances + tangent space", "xdawn_ts_lr",
                         res, participant="all", source="ours, leave-one-subject-out"))
    m0 = subj == np.unique(subj)[0]
    perm = permutation_test(make_classifier("lda_shrinkage"), F[m0], binary_y[m0],
                            n_permutations=_N_PERM[size], n_splits=10,
                            rng=np.random.default_rng(rng.integers(2**31)))
    advance(1)
    _write_csv(out / "seed001_classifiers.csv", rows,
               ["participant", "detector", "feature", "classifier", "source", "accuracy",
                "balanced_accuracy", "auc", "sensitivity", "specificity"])
    with open(out / "seed001_confusion.csv", "x", newline="") as handle:
        w = csv.writer(handle)
        w.writerow(["participant", "true"] + list(SEED001_CLASS_NAMES))
        for label, mat in confusion.items():
            for name, r in zip(SEED001_CLASS_NAMES, mat, strict=True):
                w.writerow([label, name] + [f"{v:.4f}" for v in r])
    figures = _seed001_figures(out, recordings, confusion)
    snr = _snr_curve(rng_seed, size) if snr_curve else None
    if snr is not None:
        _plot_snr(out, snr)
    return {
        "n_trials": int(y.size), "n_subjects": int(np.unique(subj).size),
        "tables": {"classifiers": rows, "confusion": confusion, "derived": derived,
                   "permutation_errp_lda": perm, "accuracy_vs_snr": snr},
        "figures": figures,
        "timing": {"features_s": feature_s, "features_per_trial_ms": 1e3 * feature_s / y.size},
        "seed_reported": SEED001_DECODING,
    }


def _snr_curve(rng_seed: int, size: str) -> list[dict]:
    """Binary error-vs-correct accuracy of shrinkage LDA against the simulator's SNR."""
    from neurocoach.eeg.decoders import make_classifier
    from neurocoach.eeg.erp_features import TimeWindowSamples
    from neurocoach.eeg.evaluation import cross_validate
    from neurocoach.eeg.io.dataset import simulate_dataset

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
    return out


def _plot_snr(out: Path, snr: list[dict]) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    x = [r["snr"] for r in snr]
    ax.plot(x, [r["balanced_accuracy"] for r in snr], "o-", label="balanced accuracy")
    ax.plot(x, [r["auc"] for r in snr], "s--", label="AUC")
    ax.set_xscale("log", base=2)
    ax.axhline(0.5, color="k", lw=0.8, ls=":")
    ax.set_xlabel("simulator SNR (x task-signal amplitude)")
    ax.set_ylabel("error vs correct, 10-fold")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "seed001_accuracy_vs_snr.png", dpi=120)
    plt.close(fig)


def _seed001_figures(out: Path, recordings, confusion: dict) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import mne

    from neurocoach.eeg.simulate_seed001 import SEED001_CLASS_NAMES, seed001_epochs
    from neurocoach.report.erp_figures import erp_contrast

    names = []
    subjects = sorted({r.subject for r in recordings})
    contrasts = (("error vs correct", lambda y: y != 2, lambda y: y == 2),
                 ("left vs right", lambda y: y < 2, lambda y: y > 2),
                 ("large vs small", lambda y: (y == 0) | (y == 4), lambda y: (y == 1) | (y == 3)))
    fig, axes = plt.subplots(len(subjects), 3, figsize=(13, 3.2 * len(subjects)),
                             squeeze=False)
    topo_data = []
    for row, s in enumerate(subjects):
        raws = [_prepare_seed001(r.raw) for r in recordings if r.subject == s]
        parts = [seed001_epochs(r, picks=["Cz"]) for r in raws]
        X = np.concatenate([p[0] for p in parts])[:, 0] * 1e6
        y = np.concatenate([p[1] for p in parts])
        t = parts[0][2] + np.arange(X.shape[1]) / raws[0].info["sfreq"]
        full = np.concatenate([seed001_epochs(r)[0] for r in raws])
        topo_data.append((raws[0].info, full, y, t))
        for col, (title, a, b) in enumerate(contrasts):
            ax = axes[row, col]
            erp_contrast(ax, t, X[a(y)], X[b(y)], tuple(title.split(" vs ")),
                         f"P{row + 1} Cz: {title}", "time after stimulus (s)")
    fig.tight_layout()
    fig.savefig(out / "seed001_erp_cz_anova.png", dpi=110)
    plt.close(fig)
    names.append("seed001_erp_cz_anova.png")
    # topographies of error minus correct at the artifact peak and at N3
    info, full, y, t = topo_data[0]
    diff = full[y != 2].mean(0) - full[y == 2].mean(0)
    lr = full[y < 2].mean(0) - full[y > 2].mean(0)
    fig, axes = plt.subplots(1, 3, figsize=(9, 3))
    for ax, (title, data, lat) in zip(axes, (("error - correct, 0.40 s (N3)", diff, 0.40),
                                             ("left - right errors, 0.26 s (saccade)", lr, 0.26),
                                             ("left - right errors, 0.45 s", lr, 0.45)),
                                      strict=True):
        k = int(np.argmin(np.abs(t - lat)))
        mne.viz.plot_topomap(data[:, k] * 1e6, info, axes=ax, show=False)
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "seed001_topographies.png", dpi=110)
    plt.close(fig)
    names.append("seed001_topographies.png")
    if confusion:
        fig, axes = plt.subplots(1, len(confusion), figsize=(4.5 * len(confusion), 4),
                                 squeeze=False)
        for ax, (label, mat) in zip(axes[0], confusion.items(), strict=True):
            ax.imshow(np.asarray(mat) * 100, vmin=0, vmax=100, cmap="Blues")
            for i in range(5):
                for j in range(5):
                    ax.text(j, i, f"{100 * mat[i][j]:.0f}", ha="center", va="center",
                            fontsize=7)
            ax.set_xticks(range(5), SEED001_CLASS_NAMES, fontsize=6, rotation=30)
            ax.set_yticks(range(5), SEED001_CLASS_NAMES, fontsize=6)
            ax.set_title(f"{label}: AdaBoost-FT, % of true class", fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "seed001_confusion.png", dpi=110)
        plt.close(fig)
        names.append("seed001_confusion.png")
    return names


# ---------------------------------------------------------------------------------------
# entry point
# ---------------------------------------------------------------------------------------


def _dispatch(paradigm, recordings, size, rng, out, advance, rng_seed, snr_curve):
    if paradigm == "errp":
        from neurocoach.experiments.decode_errp import N_SPLITS, run_errp

        return run_errp(recordings, size, rng, out, advance), {
            "scheme": "stratified k-fold per subject", "n_splits": N_SPLITS,
            "also": "leave-one-subject-out for xDAWN+TS+LR"}
    if paradigm == "seed000":
        return _run_seed000(recordings, size, rng, out, advance), {
            "scheme": "stratified k-fold", "n_splits": 5,
            "also": "leave-one-subject-out for ours"}
    return _run_seed001(recordings, size, rng, out, advance, rng_seed, snr_curve), {
        "scheme": "stratified k-fold per participant", "n_splits": 10,
        "also": "leave-one-subject-out for xDAWN+TS+LR"}


def run_benchmark(paradigm: str, out: Path, *, size: str = "small", data: Path | None = None,
                  rng_seed: int = 0, advance: Callable[[int], None] | None = None,
                  snr_curve: bool = True) -> dict:
    """Run a seed's decoding protocol and write ``benchmark.json``, CSVs and figures.

    Parameters
    ----------
    paradigm : {'seed000', 'seed001', 'errp'}
    out : Path
        An existing empty directory (:func:`~neurocoach.experiments.run_dir.new_run_dir`).
    size : {'small', 'paper'}
        Simulated dataset size when ``data`` is None (:data:`SIZES`).
    data : Path, optional
        A directory :func:`neurocoach.eeg.io.read_dataset` reads.
    rng_seed : int
        Seeds the simulation, the fold shuffles and the permutations.
    advance : callable, optional
        Called with the number of finished evaluations (progress bars).
    snr_curve : bool
        Seed 001 only: also simulate the accuracy-against-SNR curve.

    Returns
    -------
    dict
        The contents of ``benchmark.json``.
    """
    from neurocoach.eeg.io.dataset import read_dataset, simulate_dataset
    from neurocoach.experiments.run_dir import versions, write_json_exclusive

    check_option("--paradigm", paradigm, PARADIGMS)
    check_option("--size", size, ("small", "paper"))
    rng_seed = check_int("--seed", rng_seed, min_value=0)
    advance = advance or (lambda k: None)
    config = dict(SIZES[paradigm if paradigm != "errp" else "seed001"][size])
    if data is not None:
        found, recordings = read_dataset(data)
        if found is not None and found != paradigm and paradigm != "errp":
            raise InputError(f"--data {data} holds a {found} dataset; run it with "
                             f"--paradigm {found} (or --paradigm errp for error vs correct).")
        config = {"data": str(data)}
    elif paradigm == "errp":
        from neurocoach.experiments.decode_errp import simulated_errp_recordings

        recordings = simulated_errp_recordings(size, rng_seed)
        config = config | {"simulated": "seed001 observers, error vs correct"}
    else:
        recordings = simulate_dataset(paradigm, rng_seed=rng_seed, **config)
    rng = np.random.default_rng(rng_seed)
    t0 = time.perf_counter()
    with threadpool_limits(limits=1, user_api="blas"):  # many small fits: 1 thread is faster
        body, cv = _dispatch(paradigm, recordings, size, rng, out, advance, rng_seed,
                             snr_curve and data is None)
    from importlib import metadata

    extra = {}
    for name in ("pyriemann", "mne-bids", "skops", "edfio", "pybv", "pyxdf"):
        try:
            extra[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            extra[name] = "not installed"
    result = {"paradigm": paradigm, "size": size if data is None else None,
              "cv": cv, "rng_seed": rng_seed, "config": config,
              "versions": versions() | extra, "wall_s": time.perf_counter() - t0, **body}
    write_json_exclusive(out / BENCHMARK_FILE, result)
    return result

