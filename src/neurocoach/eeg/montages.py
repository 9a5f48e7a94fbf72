"""Electrode sets and the bipolar montage of seed 001 (sections II.A, II.B and II.D).

Seed 001 records 32 electrodes (gTec, 10/20 names) at 256 Hz and classifies 15
bipolar derivations over the medial and posterior scalp, away from the lateral eye
movement artifact that contaminates the frontal and temporal electrodes.

:class:`BipolarMontage` computes ``anode - cathode`` for each pair, from epochs
``(n_epochs, n_channels, n_times)`` to ``(n_epochs, n_pairs, n_times)``;
:func:`bipolar_raw` does the same on an :class:`mne.io.Raw` through
:func:`mne.set_bipolar_reference`.
"""

from __future__ import annotations

import logging
import warnings
from collections.abc import Sequence

import mne
import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin

from neurocoach._validate import InputError
from neurocoach.eeg.preprocess import check_epochs, fitted_epochs

__all__ = [
    "SEED001_CHANNELS",
    "SEED001_SFREQ_HZ",
    "SEED001_BIPOLAR_PAIRS",
    "SEED001_FRONTAL_EOG_PROXIES",
    "bipolar_names",
    "channel_indices",
    "BipolarMontage",
    "bipolar_raw",
    "with_template_positions",
]

logger = logging.getLogger(__name__)

SEED001_CHANNELS: tuple[str, ...] = (
    "Fp1", "Fp2", "F7", "F8", "F3", "F4", "T7", "T8", "C3", "C4", "P7", "P8", "P3", "P4",
    "O1", "O2", "AF3", "AF4", "FC5", "FC6", "FC1", "FC2", "CP5", "CP6", "CP1", "CP2",
    "Fz", "FCz", "Cz", "CPz", "Pz", "Oz",
)
"""The 32 electrodes of seed 001 (section II.A), in the paper's order; MNE spelling
(``Fp1`` for the paper's ``FP1``; the paper's T3/T4 in section II.B are T7/T8)."""

SEED001_SFREQ_HZ: float = 256.0
"""Sampling rate of the gUSBamp recordings of seed 001, Hz."""

SEED001_BIPOLAR_PAIRS: tuple[tuple[str, str], ...] = (
    ("C3", "P3"), ("C4", "P4"), ("P3", "O1"), ("P4", "O2"), ("CP5", "P3"), ("CP6", "P4"),
    ("CP5", "P7"), ("CP6", "P8"), ("CP1", "Pz"), ("CP2", "Pz"), ("Fz", "FCz"),
    ("FCz", "Cz"), ("Cz", "CPz"), ("CPz", "Pz"), ("Pz", "Oz"),
)
"""The 15 bipolar derivations seed 001 selected by ANOVA (section II.D), as
``(anode, cathode)``: the derivation is ``anode - cathode``."""

SEED001_FRONTAL_EOG_PROXIES: tuple[str, ...] = ("Fp1", "Fp2", "F7", "F8")
"""Frontal electrodes used as EOG proxies for ICA when no EOG channel was recorded
(seed 001 records none; the lateral eye movement is largest there, section II.B)."""


def bipolar_names(pairs: Sequence[tuple[str, str]]) -> list[str]:
    """Names ``'anode-cathode'`` of bipolar derivations."""
    return [f"{a}-{c}" for a, c in pairs]


def channel_indices(channels: Sequence[str], picks: Sequence[str], *, what: str = "channel"
                    ) -> list[int]:
    """Indices of ``picks`` in ``channels``; :class:`InputError` names any missing one."""
    channels = list(channels)
    missing = [p for p in picks if p not in channels]
    if missing:
        raise InputError(
            f"{what} {missing[0]!r} is not among the recorded channels {channels}; "
            "record it, or choose derivations from the channels present."
        )
    return [channels.index(p) for p in picks]


class BipolarMontage(TransformerMixin, BaseEstimator, auto_wrap_output_keys=None):
    """Bipolar derivations ``anode - cathode`` of epochs.

    Parameters
    ----------
    channels : sequence of str
        Channel names of the input epochs, in array order (default
        :data:`SEED001_CHANNELS`).
    pairs : sequence of (str, str)
        Derivations (default :data:`SEED001_BIPOLAR_PAIRS`).

    Attributes
    ----------
    anodes_, cathodes_ : ndarray of int
        Indices of the two electrodes of each pair.
    n_channels_in_ : int
        Channels seen in ``fit``.
    names_ : list of str
        ``'anode-cathode'`` names of the output channels.

    Notes
    -----
    Input ``(n_epochs, n_channels, n_times)`` volts; output
    ``(n_epochs, len(pairs), n_times)`` volts. Stateless: ``fit`` only validates.
    """

    def __init__(self, channels: Sequence[str] = SEED001_CHANNELS,
                 pairs: Sequence[tuple[str, str]] = SEED001_BIPOLAR_PAIRS) -> None:
        self.channels = channels
        self.pairs = pairs

    def fit(self, X: np.ndarray, y: np.ndarray | None = None) -> BipolarMontage:
        """Check the channel names against ``X``; returns ``self``."""
        X = check_epochs(X)
        if len(self.channels) != X.shape[1]:
            raise InputError(
                f"BipolarMontage was given {len(self.channels)} channel names but X has "
                f"{X.shape[1]} channels; pass the names of X's channels."
            )
        if not self.pairs:
            raise InputError("pairs must hold at least one (anode, cathode) pair.")
        for pair in self.pairs:
            if len(pair) != 2 or pair[0] == pair[1]:
                raise InputError(f"each pair must be two different names; got {pair!r}.")
        self.anodes_ = np.asarray(channel_indices(self.channels, [a for a, _ in self.pairs]))
        self.cathodes_ = np.asarray(channel_indices(self.channels, [c for _, c in self.pairs]))
        self.n_channels_in_ = X.shape[1]
        self.names_ = bipolar_names(self.pairs)
        return self

    def transform(self, X: np.ndarray) -> np.ndarray:
        """Return ``X[:, anodes] - X[:, cathodes]``."""
        X = fitted_epochs(self, X)
        return X[:, self.anodes_, :] - X[:, self.cathodes_, :]


def bipolar_raw(raw: mne.io.BaseRaw,
                pairs: Sequence[tuple[str, str]] = SEED001_BIPOLAR_PAIRS) -> mne.io.BaseRaw:
    """Bipolar derivations of a recording (MNE's :func:`mne.set_bipolar_reference`).

    Returns a new Raw holding only the derivations, named ``'anode-cathode'``; the
    same electrode may serve several pairs (seed 001 uses P3 three times).
    """
    channel_indices(raw.ch_names, [a for a, _ in pairs] + [c for _, c in pairs])
    out = mne.set_bipolar_reference(
        raw.copy().load_data(), [a for a, _ in pairs], [c for _, c in pairs],
        ch_name=bipolar_names(pairs), drop_refs=False, copy=True, verbose="error",
    )
    return out.pick(bipolar_names(pairs))


def _has_positions(info: mne.Info) -> bool:
    locs = [info["chs"][i]["loc"][:3] for i in mne.pick_types(info, eeg=True)]
    return any(np.all(np.isfinite(loc)) and np.any(loc != 0) for loc in locs)


def with_template_positions(info: mne.Info) -> mne.Info | None:
    """``info`` if its EEG channels have positions, else a copy placed on MNE's template.

    An EDF or BrainVision file often carries channel names but no positions; plots of
    topographies need them. The template is ``colin27_1020`` (``standard_1020`` on MNE
    before 1.13), matched by name without regard to case; channels it does not know stay
    unplaced. Returns None when no EEG channel can be placed.
    """
    if _has_positions(info):
        return info
    builtin = mne.channels.get_builtin_montages()
    name = "colin27_1020" if "colin27_1020" in builtin else "standard_1020"
    with warnings.catch_warnings():  # MNE 1.13 deprecates the 'standard_*' names
        warnings.filterwarnings("ignore", message=".*Montage name.*deprecated.*")
        montage = mne.channels.make_standard_montage(name)
    placed = info.copy()
    placed.set_montage(montage, on_missing="ignore", match_case=False, verbose="error")
    return placed if _has_positions(placed) else None
