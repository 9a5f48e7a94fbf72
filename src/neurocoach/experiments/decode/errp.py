"""``neurocoach decode benchmark --paradigm errp``: error vs correct on any recording.

The two public ErrP datasets (BNCI Horizon 2020 013-2015, the Kaggle BCI Challenge @
NER 2015) and a user's own recordings carry feedback events labelled ``'correct'`` /
``'error'`` but none of the seeds' protocols (no throw, no five baskets). This
benchmark runs the same honest evaluation on them: one pipeline, two classes, the
seeds' and today's decoders, nothing learnt outside the training folds.

Pipeline
--------
1. Per recording (fixed, learns nothing, computed once before the folds): EEG
   channels only (EOG kept aside as an ICA proxy); mains notch when the rate allows;
   zero-phase 1-10 Hz Butterworth (order 4; offline analysis, most ErrP energy lies
   below 10 Hz); common average reference; resampling to 256 Hz when the rate is not
   a multiple of the 64 Hz feature rate; epochs -0.2..0.8 s around each feedback.
2. Per subject, 10-fold stratified CV (seed 001's scheme) of

   * samples 0.15-0.7 s at 64 Hz + shrinkage LDA (seed 001's window, our classifier);
   * xDAWN covariances + tangent space + logistic regression (the approach of the
     Kaggle challenge's winners, pyRiemann);
   * ocular ICA (MNE, EOG or frontal proxies) *fitted inside each training fold*, then
     the same window + shrinkage LDA: shows what artifact removal adds, without leaking
     the test fold into the decomposition.
3. Across subjects: leave-one-subject-out with xDAWN + TS + LR (when there are two or
   more); a label-permutation test on the first subject shows chance level.

Without ``--data`` it simulates seed 001's observers and keeps only error vs correct,
so the command runs anywhere; simulated accuracy says nothing about real data.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from neurocoach._validate import InputError
from neurocoach.eeg.artifacts import OcularICA
from neurocoach.eeg.decoders import make_classifier, make_xdawn_ts_lr
from neurocoach.eeg.erp_features import TimeWindowSamples
from neurocoach.eeg.evaluation import cross_validate, permutation_test
from neurocoach.eeg.filters import bandpass_raw, notch_raw, resample_raw
from neurocoach.eeg.io.dataset import simulate_dataset
from neurocoach.eeg.preprocess import PickChannels, TimeWindow
from neurocoach.eeg.simulate_seed001 import SEED001_EVENT_LABELS
from neurocoach.experiments.decode.rows import (
    N_PERMUTATIONS,
    SIZES,
    check_like_first,
    cv_row,
    result_row,
    write_csv,
)
from neurocoach.report.decode_figures import errp_grand_average

__all__ = ["ERRP_LABELS", "EPOCH_S", "feedback_classes", "prepare_errp_raw", "errp_epochs",
           "run_errp"]

logger = logging.getLogger(__name__)

ERRP_LABELS: dict[str, int] = {"correct": 0, "error": 1}
"""Annotation descriptions of the two classes (1 = error)."""
EPOCH_S: tuple[float, float] = (-0.2, 0.8)
"""Epoch limits around each feedback, s."""
BAND_HZ: tuple[float, float] = (1.0, 10.0)
"""Zero-phase band-pass applied before epoching, Hz."""
N_SPLITS: int = 10
ICA_COMPONENTS: int = 15
"""ICA components fitted per training fold (bounded so that 64-channel data stays
affordable; MNE's fastica)."""
_FRONTAL = ("Fp1", "Fp2", "F7", "F8", "AF7", "AF8")


def feedback_classes(descriptions, source: str) -> dict[str, int]:
    """Each annotation description that names one class, and its class (1 = error).

    Descriptions are read as MNE reads event names: ``/``-separated tags in any order,
    so ``'error'`` selects ``'error/small/left'`` (seed 001's files) and
    ``'flight/error'`` (seed 000's), as ``epochs['error']`` would. A description with
    both tags is refused; one with neither is not a feedback event.
    """
    out = {}
    for desc in sorted(set(map(str, descriptions))):
        tags = set(desc.split("/")) & set(ERRP_LABELS)
        if len(tags) == 2:
            raise InputError(f"{source}: the annotation {desc!r} is tagged both 'correct' "
                             "and 'error'; relabel it with one of them.")
        if tags:
            out[desc] = ERRP_LABELS[tags.pop()]
    return out


def prepare_errp_raw(raw, source: str):
    """Fixed preprocessing of one recording; returns a filtered copy (EEG + EOG).

    Parameters
    ----------
    raw : mne.io.BaseRaw
        Volts, with ``'correct'`` / ``'error'`` annotations.
    source : str
        Names the recording in error messages.
    """
    import mne

    if not feedback_classes(raw.annotations.description, source):
        present = sorted(set(raw.annotations.description))
        raise InputError(f"{source}: no annotation tagged 'correct' or 'error' (found "
                         f"{present[:6]}); label each feedback event with one (a tag of an "
                         "MNE event name such as 'error/small' counts).")
    raw = raw.copy().pick(mne.pick_types(raw.info, eeg=True, eog=True))
    line = raw.info.get("line_freq") or 50.0
    if raw.info["sfreq"] > 2 * line + 10:
        raw = notch_raw(raw, line)
    raw = bandpass_raw(raw, *BAND_HZ, causal=False, order=4)
    raw.set_eeg_reference("average", projection=False, verbose="error")
    if raw.info["sfreq"] % 64:
        logger.info("%s: resampling %g Hz to 256 Hz for the 64 Hz features", source,
                    raw.info["sfreq"])
        raw = resample_raw(raw, 256.0)
    return raw


def errp_epochs(raw, source: str) -> tuple[np.ndarray, np.ndarray, list[str], int, list[str]]:
    """Cut a prepared recording into feedback-locked epochs.

    Returns
    -------
    X : ndarray, shape (n_epochs, n_eeg + n_eog, n_times)
        Epochs, volts: the EEG channels first, then any EOG channels.
    y : ndarray of int, shape (n_epochs,)
        1 = error, 0 = correct.
    names : list of str
        Channel names of ``X``'s axis 1.
    n_eeg : int
        How many of them are EEG (the decoders see only these).
    proxies : list of str
        The EOG channels, or frontal EEG electrodes when the recording has none: the
        ICA's references for ocular components.
    """
    import mne

    classes = feedback_classes(raw.annotations.description, source)
    codes = {desc: label + 1 for desc, label in classes.items()}
    events, _ = mne.events_from_annotations(raw, event_id=codes, verbose="error")
    present = {k: v + 1 for k, v in ERRP_LABELS.items() if v in classes.values()}
    epochs = mne.Epochs(raw, events, present, tmin=EPOCH_S[0],
                        tmax=EPOCH_S[1] - 1.0 / raw.info["sfreq"], baseline=None,
                        picks=["eeg", "eog"], preload=True, reject_by_annotation=False,
                        verbose="error")
    if len(epochs) < len(events):
        raise InputError(f"{source}: {len(events) - len(epochs)} feedback events lie within "
                         f"{-EPOCH_S[0]} s of the start or {EPOCH_S[1]} s of the end; crop "
                         "them or record longer.")
    types = epochs.get_channel_types()
    eeg = [n for n, t in zip(epochs.ch_names, types, strict=True) if t == "eeg"]
    eog = [n for n, t in zip(epochs.ch_names, types, strict=True) if t == "eog"]
    proxies = eog or [c for c in _FRONTAL if c in eeg]
    data = epochs.get_data(copy=False)
    X = data[:, [epochs.ch_names.index(c) for c in eeg + eog]]
    return X, epochs.events[:, 2] - 1, eeg + eog, len(eeg), proxies


def _check_classes(y: np.ndarray, label: str) -> None:
    counts = np.bincount(y, minlength=2)
    if counts.min() < N_SPLITS:
        raise InputError(f"{label}: {counts[1]} error and {counts[0]} correct epochs; "
                         f"{N_SPLITS}-fold CV needs at least {N_SPLITS} of each class.")


def _load(recordings) -> tuple:
    Xs, ys, subj = [], [], []
    names = proxies = None
    sfreq = None
    for rec in recordings:
        source = f"recording sub-{rec.subject} ses-{rec.session}"
        raw = prepare_errp_raw(rec.raw, source)
        X, y, ch, n_eeg, px = errp_epochs(raw, source)
        if names is None:
            names, proxies, sfreq = ch, px, raw.info["sfreq"]
        check_like_first(source, raw.info["sfreq"], ch, sfreq, names)
        Xs.append(X)
        ys.append(y)
        subj += [rec.subject] * len(y)
    return (np.concatenate(Xs), np.concatenate(ys), np.asarray(subj), names, n_eeg, proxies,
            sfreq)


def simulated_errp_recordings(size: str, rng_seed: int):
    """Seed 001's simulated observers with error vs correct labels only."""
    import mne

    correct = SEED001_EVENT_LABELS["correct"]
    errors = {v for k, v in SEED001_EVENT_LABELS.items() if k != "correct"}
    recs = simulate_dataset("seed001", rng_seed=rng_seed, **SIZES["seed001"][size])
    for rec in recs:
        ann = rec.raw.annotations
        desc = ["correct" if d == correct else "error" if d in errors else d
                for d in ann.description]
        rec.raw.set_annotations(mne.Annotations(ann.onset, ann.duration, desc, ann.orig_time))
    return recs


def _candidates(names: list[str], n_eeg: int, proxies: list[str], sfreq: float):
    from sklearn.pipeline import Pipeline

    cands = [
        ("EEG 0.15-0.7 s @64 Hz", "lda_shrinkage", _window_lda(n_eeg, sfreq)),
        ("EEG xDAWN covariances + tangent space", "xdawn_ts_lr", _xdawn(n_eeg, sfreq)),
    ]
    if proxies:
        ica = OcularICA(names, sfreq, proxies, n_components=min(ICA_COMPONENTS, n_eeg))
        cands.append((f"ocular ICA in folds ({'/'.join(proxies)}) + 0.15-0.7 s @64 Hz",
                      "lda_shrinkage", Pipeline([("ica", ica)] + _window_lda(n_eeg, sfreq).steps)))
    return cands


def _window_lda(n_eeg: int, sfreq: float):
    """EEG channels, samples 0.15-0.7 s at 64 Hz, standardised shrinkage LDA."""
    from sklearn.pipeline import Pipeline

    return Pipeline([("eeg", PickChannels(tuple(range(n_eeg)))),
                     ("window", TimeWindowSamples(sfreq, EPOCH_S[0]))]
                    + make_classifier("lda_shrinkage").steps)


def _xdawn(n_eeg: int, sfreq: float):
    """EEG channels, 0.15-0.7 s, xDAWN(2) covariances + tangent space + LR."""
    from sklearn.pipeline import Pipeline

    start = int(round((0.15 - EPOCH_S[0]) * sfreq))
    stop = int(round((0.7 - EPOCH_S[0]) * sfreq))
    return Pipeline([("eeg", PickChannels(tuple(range(n_eeg)))),
                     ("window", TimeWindow(start, stop))] + make_xdawn_ts_lr(2).steps)


def run_errp(recordings, size: str, rng: np.random.Generator, out: Path,
             advance: Callable[[int], None],
             on_total: Callable[[int], None] = lambda n: None) -> dict:
    """Evaluate the binary decoders on ``recordings``; write CSV and figure to ``out``.

    Returns the body of ``benchmark.json`` (``n_trials``, ``n_subjects``, ``tables``,
    ``figures``, ``timing``, ``seed_reported``).
    """
    t0 = time.perf_counter()
    X, y, subj, names, n_eeg, proxies, sfreq = _load(recordings)
    load_s = time.perf_counter() - t0
    subjects = np.unique(subj)
    for s in subjects:
        _check_classes(y[subj == s], f"subject {s}")
    on_total(subjects.size * len(_candidates(names, n_eeg, proxies, sfreq)) + 1)
    rows = []
    for p, s in enumerate(subjects):
        m = subj == s
        for feature, clf, est in _candidates(names, n_eeg, proxies, sfreq):
            rows.append(cv_row("errp", feature, clf, est, X[m], y[m], rng,
                                n_splits=N_SPLITS, participant=f"sub-{s}",
                                source="ours" if "ICA" not in feature else "ours, ICA in folds"))
            advance(1)
    if subjects.size >= 2:
        res = cross_validate(_xdawn(n_eeg, sfreq), X, y, cv="subject", groups=subj,
                             rng=np.random.default_rng(rng.integers(2**31)))
        rows.append(result_row("errp", "EEG xDAWN covariances + tangent space", "xdawn_ts_lr",
                               res, participant="all", source="ours, leave-one-subject-out"))
    m0 = subj == subjects[0]
    perm = permutation_test(_window_lda(n_eeg, sfreq), X[m0], y[m0],
                            n_permutations=N_PERMUTATIONS[size], n_splits=N_SPLITS,
                            rng=np.random.default_rng(rng.integers(2**31)))
    advance(1)
    write_csv(out / "errp_classifiers.csv", rows,
               ["participant", "detector", "feature", "classifier", "source", "accuracy",
                "balanced_accuracy", "auc", "sensitivity", "specificity"])
    fig = errp_grand_average(out, X[:, :n_eeg], y, subj, names[:n_eeg], sfreq, EPOCH_S[0])
    return {
        "n_trials": int(y.size), "n_subjects": int(subjects.size),
        "class_counts": {"error": int((y == 1).sum()), "correct": int((y == 0).sum())},
        "channels": names, "ica_proxies": proxies,
        "tables": {"classifiers": rows, "permutation_errp_lda": perm},
        "figures": [fig] if fig else [],
        "timing": {"load_and_filter_s": load_s},
        "seed_reported": {"note": "no seed reports results on these data; seed 000's and "
                                  "seed 001's own figures are under their paradigms"},
    }
