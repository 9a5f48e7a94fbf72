"""The two detectors of seed 000 (sections III.A and III.D-F) and their evaluation.

* **ERD/ERS detector** (throw onset): CAR -> Chebyshev 8-30 Hz (causal) -> C3, C4,
  P3, P4 -> db4 wavelet energy share of detail levels 4 and 5 -> standardise -> SVM
  with a Gaussian (RBF) kernel, ``C = 0.5``, ``sigma = 0.75`` (Table III a, best).
  sklearn's RBF kernel is ``exp(-gamma |x - x'|^2)``, so ``gamma = 1 / (2 sigma^2)``.
* **ErrP detector** (perceived failure): CAR -> Chebyshev 8-30 Hz (causal) -> Fz,
  Cz, Pz -> 7th-order AAR parameters -> standardise -> SVM with a polynomial kernel,
  ``C = 1``, degree ``d = 3`` (Table III b, best). The kernel is the textbook (and
  MATLAB ``fitcsvm``) form ``(g x . x' + 1)^d`` with ``g = 1 / n_features`` on the
  standardised features (sklearn ``gamma="scale"``, ``coef0=1``). The seed gives no
  scale; with ``g = 1`` the kernel values reach ``(n_features + 1)^3`` and libsvm needed
  147 s to fit 2,000 epochs on this machine (versus 1.2 s), which makes the seed's
  18,000-trial protocol infeasible, with no gain in accuracy.

What each detector sees, and what an online system has at decision time
------------------------------------------------------------------------
Online, EEG arrives continuously and a causal filter can run on the stream, so at the
end of a window the system holds every sample up to that instant and none after it.

* ERD/ERS: the decision is made at the end of the MPE window (sample 400 of a
  trial), in parallel with the ball flight. :func:`erd_epochs` gives the detector the
  1 s MPE window (label 1) and, as the paper's "no ERD/ERS" class, the 1 s fixation
  window of the same trial (label 0, baseline/rest of the same electrodes). Each
  window is filtered on its own, with the causal filter started in the steady state
  of the window's first sample (``initial_state='step'``). A longer causal lead-in
  would be available online before the MPE window, but not before the fixation window
  of a simulated trial (it is the trial's first sample); giving one class a settled
  filter and the other a start-up transient would let the classifier detect the
  transient instead of the ERD. Both classes are therefore treated alike.
* ErrP: the decision is made during the 0.65 s decide window, after the 0.8 s
  flight window (samples 400-560). :func:`errp_epochs` gives the detector the trial
  from its first sample up to the end of the flight window (samples 0-560, everything
  an online system has then); the pipeline filters all of it causally and then keeps
  the flight window (:class:`~neurocoach.eeg.preprocess.TimeWindow`), so the filter
  has settled by flight onset. Both classes share the same lead-in.

No step uses a sample after its window's end: every filter is causal and the features
are computed from the window alone.

What the paper's choices do on simulated people
-----------------------------------------------
Measured on the default simulated person (:mod:`neurocoach.eeg.simulate`, 400
trials of which 58 % perceived failures, 5-fold CV; pinned down in
``tests/test_detectors.py``): ERD/ERS paper 0.53 accuracy (sensitivity 0.28,
specificity 0.78), :data:`ERD_VARIANT` 0.72 (0.72/0.72); ErrP paper band 0.52
(0.52/0.51), 1-10 Hz band 0.50 (0.52/0.47), chance 0.54.

* Energy *percentages* are scale-free. An ERD that lowers mu and beta power together
  barely changes the shares of D4/D5, so the paper's ERD/ERS detector stays close to
  chance, although the ERD itself is plain in the log band power.
  :data:`ERD_VARIANT` (log energies of D3/D4) detects it.
* AAR coefficients of a standardised window describe its spectral *shape*; a
  few-microvolt ErrP adds at most a few per cent to the window's variance (the
  seven-electrode CAR also removes about half of the broad ErrP at Cz, the part
  common to all electrodes), so the ErrP detector is near chance in both the
  paper's 8-30 Hz band and the 1-10 Hz variant. Even an ideal linear detector of
  the known waveform reaches only about 0.6 on these three electrodes; the paper's
  96.8 % would need an ErrP several times larger, or another difference between
  the classes (eye or muscle artefacts, for instance).

Cross-validation (:func:`cross_validate_detector`) refits a clone of the whole
pipeline on each training fold, so nothing (filter, scaler, SVM) sees the held-out
fold.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import numpy as np
from sklearn.base import clone
from sklearn.discriminant_analysis import LinearDiscriminantAnalysis
from sklearn.model_selection import StratifiedKFold
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.eeg.artifacts import OcularICA
from neurocoach.eeg.features import AARFeatures, BinMeans, WaveletEnergy
from neurocoach.eeg.preprocess import (
    DEFAULT_RIPPLE_DB,
    ChebyshevBandpass,
    CommonAverageReference,
    PickChannels,
    TimeWindow,
    check_epochs,
)
from neurocoach.eeg.simulate import (
    DEFAULT_PARAMS,
    SEED000_CHANNELS,
    EEGSimulatorParams,
    _check_labels,
    _check_rng,
    phase_slices,
)

__all__ = [
    "ERD_CHANNELS",
    "ERRP_CHANNELS",
    "ERRP_BAND_VARIANT_HZ",
    "ERD_VARIANT",
    "rbf_gamma",
    "make_erd_detector",
    "make_errp_detector",
    "make_errp_detector_ours",
    "DETECTOR_PAIRS",
    "make_detector_pair",
    "erd_epochs",
    "errp_epochs",
    "errp_window",
    "sensitivity_specificity",
    "cross_validate_detector",
]

logger = logging.getLogger(__name__)

ERD_CHANNELS: tuple[str, ...] = ("C3", "C4", "P3", "P4")
"""Electrodes of the ERD/ERS detector (section II)."""
ERRP_CHANNELS: tuple[str, ...] = ("Fz", "Cz", "Pz")
"""Electrodes of the ErrP detector (section II)."""
ERRP_BAND_VARIANT_HZ: tuple[float, float] = (1.0, 10.0)
"""Our variant band for the ErrP detector: most ErrP energy lies below 10 Hz."""
ERD_VARIANT: dict[str, object] = {
    "details": (3, 4),
    "wavelet_output": "log_energy",
    "C": 1.0,
    "sigma": 2.0,
}
"""Our variant of the ERD/ERS detector, ``make_erd_detector(**ERD_VARIANT)``.

At 200 Hz the db4 detail levels D3 (12.5-25 Hz) and D4 (6.25-12.5 Hz) hold the beta
and mu rhythms (D5, 3-6 Hz, lies below the 8 Hz band edge); their log energies see a
power drop that energy *shares* do not; ``C = 1``, ``sigma = 2`` come from the
paper's own Table III grid (``sigma = 0.75`` over-fits once the features carry
information)."""


def rbf_gamma(sigma: float) -> float:
    """sklearn RBF ``gamma`` for a Gaussian kernel ``exp(-|x-x'|^2 / (2 sigma^2))``."""
    sigma = check_float("sigma", sigma, min_value=0.0, min_inclusive=False)
    return 1.0 / (2.0 * sigma**2)


def _channel_indices(channels: Sequence[str], picks: Sequence[str]) -> list[int]:
    channels = list(channels)
    missing = [p for p in picks if p not in channels]
    if missing:
        raise InputError(f"picks {missing!r} are not among channels {channels!r}.")
    return [channels.index(p) for p in picks]


def _check_band(band_hz: Sequence[float], sfreq_hz: float) -> tuple[float, float]:
    if len(band_hz) != 2:
        raise InputError(f"band_hz must be (low, high) in Hz; got {band_hz!r}.")
    lo = check_float("band_hz[0]", band_hz[0], min_value=0.0, min_inclusive=False)
    hi = check_float("band_hz[1]", band_hz[1], min_value=lo, max_value=sfreq_hz / 2,
                     min_inclusive=False, max_inclusive=False)
    return lo, hi


#: The electrode that stands in for an EOG channel in the blink ICA: seed 000 records
#: no EOG, and Fz is the most frontal of its seven electrodes.
BLINK_PROXIES: tuple[str, ...] = ("Fz",)


def blink_ica(channels: Sequence[str], sfreq_hz: float) -> OcularICA:
    """Seed 000's eye-blink ICA (section III.D): components correlating with Fz removed.

    FastICA through MNE, fitted on every 4th sample of the training epochs (200
    iterations; 1.8 s for 400 trials here, against 13 s on every sample with 400, for the
    same component found) and refitted in every cross-validation fold like any step.
    """
    return OcularICA(channels=tuple(channels), sfreq_hz=sfreq_hz, eog_proxies=BLINK_PROXIES,
                     threshold=0.5, max_iter=200, decim=4)


def _front(channels, sfreq_hz, band_hz, picks, order, ripple_db, window, ocular_ica=False):
    sfreq_hz = check_float("sfreq_hz", sfreq_hz, min_value=0.0, min_inclusive=False)
    lo, hi = _check_band(band_hz, sfreq_hz)
    steps = [
        ("car", CommonAverageReference()),
        *([("ocular_ica", blink_ica(channels, sfreq_hz))] if ocular_ica else []),
        ("bandpass", ChebyshevBandpass(lo, hi, sfreq_hz, order, ripple_db, causal=True,
                                       initial_state="step")),
        ("pick", PickChannels(_channel_indices(channels, picks))),
    ]
    if window is not None:
        if len(window) != 2:
            raise InputError(f"window must be (start_sample, stop_sample); got {window!r}.")
        start = check_int("window[0]", window[0], min_value=0)
        stop = check_int("window[1]", window[1], min_value=start + 1)
        steps.append(("window", TimeWindow(start, stop)))
    return steps


def make_erd_detector(
    channels: Sequence[str] = SEED000_CHANNELS,
    sfreq_hz: float = 200.0,
    C: float = 0.5,
    sigma: float = 0.75,
    band_hz: Sequence[float] = (8.0, 30.0),
    *,
    picks: Sequence[str] = ERD_CHANNELS,
    window: tuple[int, int] | None = None,
    order: int = 5,
    ripple_db: float = DEFAULT_RIPPLE_DB,
    wavelet: str = "db4",
    level: int = 5,
    details: Sequence[int] = (4, 5),
    wavelet_output: str = "percent",
    ocular_ica: bool = False,
) -> Pipeline:
    """ERD/ERS (throw onset) detector of seed 000.

    Parameters
    ----------
    channels : sequence of str
        Channel names of the epochs it will receive, in array order.
    sfreq_hz : float
        Sampling rate, Hz.
    C : float
        SVM penalty (0.5, Table III a).
    sigma : float
        Gaussian-kernel width on standardised features (0.75, Table III a);
        ``gamma = 1 / (2 sigma^2)``.
    band_hz : (float, float)
        Chebyshev pass band, Hz (8-30 Hz, section III.D).
    picks : sequence of str
        Electrodes used (C3, C4, P3, P4).
    window : (int, int) or None
        Crop ``[start, stop)`` samples after filtering; None uses the whole epoch
        (:func:`erd_epochs` already gives the 1 s windows).
    order, ripple_db
        Chebyshev type I order and pass-band ripple (dB).
    wavelet, level, details, wavelet_output
        :class:`~neurocoach.eeg.features.WaveletEnergy` settings (db4, 5, (4, 5),
        ``'percent'``: seed 000). :data:`ERD_VARIANT` holds our variant, which sees
        an ERD that the paper's energy shares cannot (see the module docstring).

    Returns
    -------
    sklearn.pipeline.Pipeline
        Steps ``car, bandpass, pick, [window,] features, scale, svm``. Input epochs
        ``(n_epochs, n_channels, n_times)`` in volts; ``predict`` gives 1 for ERD/ERS.
    """
    C = check_float("C", C, min_value=0.0, min_inclusive=False)
    steps = _front(channels, sfreq_hz, band_hz, picks, order, ripple_db, window, ocular_ica)
    steps += [
        ("features", WaveletEnergy(wavelet=wavelet, level=level, details=tuple(details),
                                   output=wavelet_output)),
        ("scale", StandardScaler()),
        ("svm", SVC(kernel="rbf", C=C, gamma=rbf_gamma(sigma))),
    ]
    return Pipeline(steps)


def errp_window(params: EEGSimulatorParams = DEFAULT_PARAMS) -> tuple[int, int]:
    """Flight window ``(start, stop)`` in samples, within an :func:`errp_epochs` epoch."""
    sl = phase_slices(params)["flight"]
    return sl.start, sl.stop


def make_errp_detector(
    channels: Sequence[str] = SEED000_CHANNELS,
    sfreq_hz: float = 200.0,
    C: float = 1.0,
    degree: int = 3,
    band_hz: Sequence[float] = (8.0, 30.0),
    *,
    picks: Sequence[str] = ERRP_CHANNELS,
    window: tuple[int, int] | None = errp_window(),
    order: int = 5,
    ripple_db: float = DEFAULT_RIPPLE_DB,
    aar_order: int = 7,
    update_coefficient: float = 0.0085,
    gamma: float | str = "scale",
    coef0: float = 1.0,
    ocular_ica: bool = False,
) -> Pipeline:
    """ErrP (perceived failure) detector of seed 000.

    Parameters
    ----------
    channels : sequence of str
        Channel names of the epochs it will receive, in array order.
    sfreq_hz : float
        Sampling rate, Hz.
    C : float
        SVM penalty (1, Table III b).
    degree : int
        Polynomial kernel degree (3, Table III b).
    band_hz : (float, float)
        Chebyshev pass band, Hz. The paper's 8-30 Hz removes most of the ErrP,
        whose energy lies below 10 Hz; :data:`ERRP_BAND_VARIANT_HZ` (1-10 Hz) is our
        variant.
    picks : sequence of str
        Electrodes used (Fz, Cz, Pz).
    window : (int, int) or None
        Crop ``[start, stop)`` samples after filtering. The default is the flight
        window of an :func:`errp_epochs` epoch with default parameters (400-560); pass
        ``errp_window(params)`` for other timings, None to use the whole epoch.
    order, ripple_db
        Chebyshev type I order and pass-band ripple (dB).
    aar_order, update_coefficient
        :class:`~neurocoach.eeg.features.AARFeatures` settings (7, 0.0085).
    gamma, coef0
        sklearn polynomial kernel ``(gamma x.x' + coef0)^degree``; the defaults give
        ``(x.x' / n_features + 1)^degree`` on standardised features (see the module
        docstring for why not ``gamma = 1``).

    Returns
    -------
    sklearn.pipeline.Pipeline
        Steps ``car, bandpass, pick, [window,] features, scale, svm``; ``predict``
        gives 1 for ErrP.
    """
    C = check_float("C", C, min_value=0.0, min_inclusive=False)
    degree = check_int("degree", degree, min_value=1, max_value=10)
    if gamma != "scale":
        gamma = check_float("gamma", gamma, min_value=0.0, min_inclusive=False)
    coef0 = check_float("coef0", coef0)
    steps = _front(channels, sfreq_hz, band_hz, picks, order, ripple_db, window, ocular_ica)
    steps += [
        ("features", AARFeatures(order=aar_order, update_coefficient=update_coefficient)),
        ("scale", StandardScaler()),
        ("svm", SVC(kernel="poly", C=C, degree=degree, gamma=gamma, coef0=coef0)),
    ]
    return Pipeline(steps)


def _check_trials(trials: object, params: EEGSimulatorParams) -> np.ndarray:
    trials = check_epochs(trials, "trials")
    n_ch = len(params.channels)
    T = phase_slices(params)["decide"].stop
    if trials.shape[1] != n_ch or trials.shape[2] != T:
        raise InputError(
            f"trials must have shape (n_trials, {n_ch}, {T}) for these params; "
            f"got {trials.shape}."
        )
    return trials


def erd_epochs(
    trials: np.ndarray, params: EEGSimulatorParams = DEFAULT_PARAMS
) -> tuple[np.ndarray, np.ndarray]:
    """Epochs and labels for the ERD/ERS detector (offline calibration protocol).

    Parameters
    ----------
    trials : ndarray, shape (n_trials, n_channels, n_times)
        Whole throw trials (volts), e.g. :func:`~neurocoach.eeg.simulate.simulate_trials`
        with ``erd`` all True.
    params : EEGSimulatorParams
        Timing of the trials.

    Returns
    -------
    X : ndarray, shape (2 * n_trials, n_channels, n_mpe)
        First the MPE windows of all trials, then their fixation windows.
    y : ndarray of int, shape (2 * n_trials,)
        1 for MPE (ERD/ERS present), 0 for fixation (rest).
    """
    trials = _check_trials(trials, params)
    sl = phase_slices(params)
    mpe, fix = sl["mpe"], sl["fixation"]
    if mpe.stop - mpe.start != fix.stop - fix.start:
        raise InputError(
            "erd_epochs needs fixation and MPE windows of equal length; got "
            f"{fix.stop - fix.start} and {mpe.stop - mpe.start} samples."
        )
    X = np.concatenate([trials[:, :, mpe], trials[:, :, fix]], axis=0)
    n = trials.shape[0]
    y = np.concatenate([np.ones(n, int), np.zeros(n, int)])
    return X, y


def errp_epochs(
    trials: np.ndarray, errp: np.ndarray, params: EEGSimulatorParams = DEFAULT_PARAMS
) -> tuple[np.ndarray, np.ndarray]:
    """Epochs and labels for the ErrP detector.

    Parameters
    ----------
    trials : ndarray, shape (n_trials, n_channels, n_times)
        Whole throw trials, volts.
    errp : array of bool, shape (n_trials,)
        Whether each trial carries an ErrP.
    params : EEGSimulatorParams
        Timing of the trials.

    Returns
    -------
    X : ndarray, shape (n_trials, n_channels, flight_stop)
        Each trial from its first sample to the end of the flight window (560 with the
        defaults): what an online system holds when it must decide. The detector's
        pipeline crops the flight window after filtering (:func:`errp_window`).
    y : ndarray of int, shape (n_trials,)
        1 for ErrP, 0 for none.
    """
    trials = _check_trials(trials, params)
    y = _check_labels("errp", errp, trials.shape[0]).astype(int)
    stop = phase_slices(params)["flight"].stop
    return trials[:, :, :stop], y


def sensitivity_specificity(y_true: np.ndarray, y_pred: np.ndarray) -> tuple[float, float]:
    """True-positive rate of class 1 and true-negative rate of class 0.

    Returns ``nan`` for a rate whose class is absent from ``y_true``.
    """
    y_true = np.asarray(y_true).astype(int)
    y_pred = np.asarray(y_pred).astype(int)
    if y_true.shape != y_pred.shape:
        raise InputError(f"y_true and y_pred differ in shape: {y_true.shape}, {y_pred.shape}.")
    pos, neg = y_true == 1, y_true == 0
    sens = float(np.mean(y_pred[pos] == 1)) if pos.any() else float("nan")
    spec = float(np.mean(y_pred[neg] == 0)) if neg.any() else float("nan")
    return sens, spec


def cross_validate_detector(
    pipeline: Pipeline,
    X: np.ndarray,
    y: np.ndarray,
    n_splits: int = 5,
    *,
    rng: np.random.Generator,
) -> dict[str, object]:
    """Stratified k-fold cross-validation of a detector, as in seed 000 (5 folds).

    Parameters
    ----------
    pipeline : sklearn estimator
        E.g. :func:`make_erd_detector`; a fresh clone is fitted on every training fold.
    X : ndarray, shape (n_epochs, n_channels, n_times)
        Epochs (volts), e.g. from :func:`erd_epochs` / :func:`errp_epochs`.
    y : array of {0, 1}, shape (n_epochs,)
        1 = signal present (positive class).
    n_splits : int
        Number of folds.
    rng : numpy.random.Generator
        Seeds the fold shuffle (``StratifiedKFold(shuffle=True)``).

    Returns
    -------
    dict
        ``accuracy`` (mean of the fold accuracies, as the paper averages folds),
        ``sensitivity`` and ``specificity`` (pooled over the out-of-fold predictions),
        ``n_epochs``, ``n_positive``, ``fold_accuracy`` (list) and ``y_pred`` (the
        out-of-fold predictions, shape (n_epochs,)).
    """
    _check_rng(rng)
    X = check_epochs(X)
    y = _check_labels("y", y, X.shape[0]).astype(int)
    n_splits = check_int("n_splits", n_splits, min_value=2)
    counts = np.bincount(y, minlength=2)
    if counts.min() < n_splits:
        raise InputError(
            f"each class needs at least n_splits={n_splits} epochs; got {counts.tolist()}."
        )
    cv = StratifiedKFold(n_splits=n_splits, shuffle=True,
                         random_state=int(rng.integers(0, 2**31 - 1)))
    y_pred = np.empty_like(y)
    fold_acc = []
    for train, test in cv.split(np.zeros(y.size), y):
        model = clone(pipeline).fit(X[train], y[train])
        y_pred[test] = model.predict(X[test])
        fold_acc.append(float(np.mean(y_pred[test] == y[test])))
    sens, spec = sensitivity_specificity(y, y_pred)
    result = {
        "accuracy": float(np.mean(fold_acc)),
        "sensitivity": sens,
        "specificity": spec,
        "n_epochs": int(y.size),
        "n_positive": int(counts[1]),
        "fold_accuracy": fold_acc,
        "y_pred": y_pred,
    }
    logger.info(
        "cross-validated %s: accuracy %.3f, sensitivity %.3f, specificity %.3f (%d epochs)",
        type(pipeline).__name__, result["accuracy"], sens, spec, y.size,
    )
    return result


def make_errp_detector_ours(
    sfreq_hz: float = 200.0,
    band_hz: Sequence[float] = ERRP_BAND_VARIANT_HZ,
    *,
    window: tuple[int, int] = errp_window(),
    order: int = 5,
    ripple_db: float = DEFAULT_RIPPLE_DB,
    bin_samples: int = 10,
    ocular_ica: bool = False,
    channels: Sequence[str] = SEED000_CHANNELS,
) -> Pipeline:
    """Our ErrP detector: the waveform itself, where the seed's pair sees spectra.

    Causal Chebyshev band-pass 1-10 Hz (most ErrP energy lies below 10 Hz), the flight
    window, 50 ms bin means of all 7 channels (no common average: with 7 electrodes, 3
    of them on the midline where the ErrP is, CAR subtracts a large share of the ErrP
    itself), and shrinkage LDA (Ledoit-Wolf), the standard single-trial ErrP classifier
    (Blankertz et al. 2011, "Single-trial analysis and classification of ERP
    components"). Takes the same :func:`errp_epochs` input as the seed's detector.
    """
    sfreq_hz = check_float("sfreq_hz", sfreq_hz, min_value=0.0, min_inclusive=False)
    lo, hi = _check_band(band_hz, sfreq_hz)
    start = check_int("window[0]", window[0], min_value=0)
    stop = check_int("window[1]", window[1], min_value=start + 1)
    return Pipeline([
        *([("ocular_ica", blink_ica(channels, sfreq_hz))] if ocular_ica else []),
        ("bandpass", ChebyshevBandpass(lo, hi, sfreq_hz, order, ripple_db, causal=True,
                                       initial_state="step")),
        ("window", TimeWindow(start, stop)),
        ("features", BinMeans(bin_samples)),
        ("lda", LinearDiscriminantAnalysis(solver="lsqr", shrinkage="auto")),
    ])


DETECTOR_PAIRS: tuple[str, ...] = ("paper", "ours")
"""Named (ERD/ERS, ErrP) detector pairs: seed 000's chosen pairs, and ours."""


def make_detector_pair(name: str = "ours", *, ocular_ica: bool = False
                       ) -> tuple[Pipeline, Pipeline]:
    """Return unfitted ``(erd_detector, errp_detector)`` of the named pair.

    ``"paper"``: db4 energy shares + RBF SVM, AAR(7) + polynomial SVM, both after CAR
    and the 8-30 Hz Chebyshev (seed 000, Tables II-III). ``"ours"``: log energies of the
    mu and beta wavelet levels + RBF SVM (:data:`ERD_VARIANT`), and
    :func:`make_errp_detector_ours`. ``ocular_ica`` adds seed 000's eye-blink ICA
    (:func:`blink_ica`) to both detectors, after the common average (ours: first).
    """
    check_option("detectors", name, DETECTOR_PAIRS)
    if name == "paper":
        return make_erd_detector(ocular_ica=ocular_ica), make_errp_detector(
            ocular_ica=ocular_ica)
    return (make_erd_detector(**ERD_VARIANT, ocular_ica=ocular_ica),
            make_errp_detector_ours(ocular_ica=ocular_ica))
