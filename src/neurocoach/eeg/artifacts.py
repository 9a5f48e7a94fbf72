"""Artifact handling: ICA ocular removal and amplitude-based epoch rejection.

* :class:`OcularICA` fits MNE's :class:`mne.preprocessing.ICA` on the *training*
  epochs only (it is a scikit-learn transformer, so cross-validation refits it per
  fold), marks the components that correlate with EOG channels, or with frontal
  electrodes used as EOG proxies when no EOG was recorded (seed 001 has none;
  :data:`~neurocoach.eeg.montages.SEED001_FRONTAL_EOG_PROXIES`), and removes them
  from every epoch it transforms. :func:`remove_ocular_raw` does the same on a Raw.
* :func:`reject_by_amplitude` drops epochs whose peak-to-peak amplitude exceeds a
  threshold on any channel and returns a :class:`RejectionReport` that counts what
  it dropped, per channel and per class. A fixed threshold learns nothing from the
  data, so it may run before cross-validation.
"""

from __future__ import annotations

import inspect
import logging
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import mne
import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.exceptions import ConvergenceWarning

from neurocoach._validate import InputError, check_float, check_int
from neurocoach.eeg.montages import SEED001_FRONTAL_EOG_PROXIES, channel_indices
from neurocoach.eeg.preprocess import check_epochs, fitted_epochs

__all__ = ["OcularICA", "remove_ocular_raw", "RejectionReport", "reject_by_amplitude"]

logger = logging.getLogger(__name__)


def _new_ica(seed: int, **kwargs) -> mne.preprocessing.ICA:
    """MNE's ICA seeded by ``rng`` where this MNE has it (1.13 deprecates ``random_state``)."""
    params = inspect.signature(mne.preprocessing.ICA).parameters
    key = "rng" if "rng" in params else "random_state"
    return mne.preprocessing.ICA(method="fastica", **{key: seed}, **kwargs)


def _find_ocular(ica: mne.preprocessing.ICA, inst: mne.io.BaseRaw | mne.BaseEpochs,
                 proxies: Sequence[str], threshold: float) -> list[int]:
    found: set[int] = set()
    for ch in proxies:
        idx, _ = ica.find_bads_eog(inst, ch_name=ch, threshold=threshold,
                                   measure="correlation", verbose="error")
        found.update(int(i) for i in idx)
    return sorted(found)


class OcularICA(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Remove ocular components found by ICA (MNE), fitted on training epochs.

    Parameters
    ----------
    channels : sequence of str
        Names of the input channels, in array order.
    sfreq_hz : float
        Sampling rate, Hz.
    eog_proxies : sequence of str
        EOG channels, or frontal electrodes standing in for them (default Fp1, Fp2,
        F7, F8).
    n_components : int or float
        Passed to :class:`mne.preprocessing.ICA` (default 0.99 of the variance).
    threshold : float
        Absolute correlation between a component's time course and a proxy above
        which the component counts as ocular (default 0.5).
    random_state : int
        Seed of the ICA.
    max_iter : int
        FastICA's iteration limit (default 400).
    decim : int or None
        Fit on every ``decim``-th sample only (MNE's ``ICA.fit(decim=)``); ``transform``
        uses every sample. Default None: all.

    Attributes
    ----------
    ica_ : mne.preprocessing.ICA
        The fitted decomposition; ``ica_.exclude`` lists the removed components.
    n_channels_in_ : int

    Notes
    -----
    Input and output ``(n_epochs, n_channels, n_times)``, volts. Uses the Picard-free
    ``fastica`` method so that no optional dependency is needed.
    """

    def __init__(self, channels: Sequence[str] = (), sfreq_hz: float = 256.0,
                 eog_proxies: Sequence[str] = SEED001_FRONTAL_EOG_PROXIES,
                 n_components: int | float = 0.99, threshold: float = 0.5,
                 random_state: int = 0, max_iter: int = 400,
                 decim: int | None = None) -> None:
        self.channels = channels
        self.sfreq_hz = sfreq_hz
        self.eog_proxies = eog_proxies
        self.n_components = n_components
        self.threshold = threshold
        self.random_state = random_state
        self.max_iter = max_iter
        self.decim = decim

    def _epochs(self, X: np.ndarray) -> mne.EpochsArray:
        info = mne.create_info(list(self.channels), float(self.sfreq_hz), ch_types="eeg")
        return mne.EpochsArray(X.copy(), info, verbose="error")  # ICA.apply works in place

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> OcularICA:
        """Fit the ICA on ``X`` and choose the ocular components; returns ``self``."""
        X = check_epochs(X)
        if len(self.channels) != X.shape[1]:
            raise InputError(f"OcularICA was given {len(self.channels)} channel names for "
                             f"{X.shape[1]} channels; pass the names of X's channels.")
        channel_indices(self.channels, self.eog_proxies, what="EOG proxy")
        threshold = check_float("threshold", self.threshold, min_value=0.0, max_value=1.0,
                                min_inclusive=False)
        epochs = self._epochs(X)
        max_iter = check_int("max_iter", self.max_iter, min_value=1)
        decim = None if self.decim is None else check_int("decim", self.decim, min_value=1)
        ica = _new_ica(self.random_state, n_components=self.n_components, max_iter=max_iter)
        with warnings.catch_warnings():  # FastICA's non-convergence on Gaussian sources
            warnings.filterwarnings("ignore", category=ConvergenceWarning)
            ica.fit(epochs, decim=decim, verbose="error")
        ica.exclude = _find_ocular(ica, epochs, self.eog_proxies, threshold)
        logger.info("OcularICA: %d of %d components removed as ocular", len(ica.exclude),
                    ica.n_components_)
        self.ica_ = ica
        self.n_channels_in_ = X.shape[1]
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Remove the ocular components; shape unchanged."""
        X = fitted_epochs(self, X)
        if not self.ica_.exclude:
            return X
        return self.ica_.apply(self._epochs(X), verbose="error").get_data(copy=False)


def remove_ocular_raw(raw: mne.io.BaseRaw,
                      eog_proxies: Sequence[str] = SEED001_FRONTAL_EOG_PROXIES, *,
                      n_components: int | float = 0.99, threshold: float = 0.5,
                      random_state: int = 0) -> tuple[mne.io.BaseRaw, list[int]]:
    """ICA ocular removal on a whole recording (offline, not cross-validated).

    Fits on a 1 Hz high-passed copy (ICA is unreliable with slow drifts), then removes
    the components from the original. Returns ``(cleaned copy, excluded components)``.
    Inside cross-validation use :class:`OcularICA` instead.
    """
    eog = [ch for ch in raw.ch_names if raw.get_channel_types([ch])[0] == "eog"]
    proxies = eog or list(eog_proxies)
    channel_indices(raw.ch_names, proxies, what="EOG proxy")
    hp = raw.copy().load_data().filter(1.0, None, picks="all", verbose="error")
    ica = _new_ica(random_state, n_components=n_components, max_iter=400)
    ica.fit(hp, picks="eeg", verbose="error")
    ica.exclude = _find_ocular(ica, hp, proxies, threshold)
    return ica.apply(raw.copy().load_data(), verbose="error"), list(ica.exclude)


@dataclass
class RejectionReport:
    """What :func:`reject_by_amplitude` dropped.

    Attributes
    ----------
    threshold_uv : float
        Peak-to-peak limit, µV.
    n_epochs, n_kept, n_dropped : int
    dropped : list of int
        Indices of the dropped epochs in the input.
    by_channel : dict of str to int
        For each channel, how many dropped epochs exceeded the limit there.
    by_class : dict of str to int
        Dropped epochs per label (``str(label)``).
    """

    threshold_uv: float
    n_epochs: int
    n_kept: int
    n_dropped: int
    dropped: list[int] = field(default_factory=list)
    by_channel: dict[str, int] = field(default_factory=dict)
    by_class: dict[str, int] = field(default_factory=dict)

    def summary(self) -> str:
        """One line for logs and reports."""
        worst = sorted(self.by_channel.items(), key=lambda kv: -kv[1])[:3]
        return (f"rejected {self.n_dropped} of {self.n_epochs} epochs "
                f"(peak-to-peak > {self.threshold_uv:g} uV); by class {self.by_class}; "
                f"worst channels {dict(worst)}")


def reject_by_amplitude(X: np.ndarray, y: np.ndarray, channels: Sequence[str],
                        threshold_uv: float = 100.0, *, min_per_class: int = 1
                        ) -> tuple[np.ndarray, np.ndarray, RejectionReport]:
    """Drop epochs whose peak-to-peak amplitude exceeds ``threshold_uv`` anywhere.

    Parameters
    ----------
    X : ndarray, shape (n_epochs, n_channels, n_times)
        Volts.
    y : ndarray, shape (n_epochs,)
        Labels (counted per class in the report).
    channels : sequence of str
        Channel names (for the report).
    threshold_uv : float
        Peak-to-peak limit, µV (default 100).
    min_per_class : int
        Raise if fewer epochs than this remain in a class that was present.

    Returns
    -------
    X_kept, y_kept : ndarray
    report : RejectionReport
    """
    X = check_epochs(X)
    y = np.asarray(y)
    if y.shape != (X.shape[0],):
        raise InputError(f"y must have one label per epoch ({X.shape[0]}); got {y.shape}.")
    if len(channels) != X.shape[1]:
        raise InputError(f"{len(channels)} channel names for {X.shape[1]} channels.")
    thr = check_float("threshold_uv", threshold_uv, min_value=0.0, min_inclusive=False)
    min_per_class = check_int("min_per_class", min_per_class, min_value=0)
    ptp = np.ptp(X, axis=2) * 1e6  # (n, ch) in µV
    over = ptp > thr
    bad = over.any(axis=1)
    labels = [str(v) for v in np.unique(y)]
    report = RejectionReport(
        threshold_uv=thr, n_epochs=int(X.shape[0]), n_kept=int((~bad).sum()),
        n_dropped=int(bad.sum()), dropped=[int(i) for i in np.flatnonzero(bad)],
        by_channel={ch: int(over[bad, i].sum()) for i, ch in enumerate(channels)
                    if over[bad, i].any()},
        by_class={lab: int(bad[y.astype(str) == lab].sum()) for lab in labels},
    )
    for lab in labels:
        left = int((~bad & (y.astype(str) == lab)).sum())
        if left < min_per_class:
            raise InputError(
                f"amplitude rejection at {thr:g} uV leaves {left} epochs of class {lab}; "
                "raise the threshold or clean the artifacts (e.g. OcularICA) first.")
    logger.info("%s", report.summary())
    return X[~bad], y[~bad], report
