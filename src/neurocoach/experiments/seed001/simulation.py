"""Seed 001's learning study on simulated observers, through the EEG layer.

Per simulated participant:

1. **Observer**: :func:`neurocoach.eeg.simulate_seed001.draw_subject_seed001` around
   the default participant with the participant's simulator SNR
   (:data:`SIM_PARTICIPANTS`: P1 the better one, as in the seed), one
   :func:`~neurocoach.eeg.simulate_seed001.draw_session` per experiment.
2. **First experiment (calibration)**: the seed's protocol (sequences of 10 movements,
   5 sequences per trial, ``calibration_trials`` trials; 12 in the paper, about 120
   ERPs per basket) with the centre basket correct, simulated by
   :func:`~neurocoach.eeg.simulate_seed001.simulate_seed001`.
3. **Decoder**: the seed's pipeline on the EEG layer's pieces (mains notch, causal
   0.5-10 Hz Butterworth, common average reference on the recording; epochs; the 15
   bipolar derivations; samples 0.15-0.7 s at 64 Hz; AdaBoost over functional trees),
   10-fold stratified cross-validation gives ``confusion`` (what a learner may know),
   then the decoder is refitted on all calibration epochs.
4. **Transfer**: the observer freely chooses a basket (P1 the 4th from the left, P2
   the leftmost, as the seed's participants); a second session is simulated by
   :func:`simulate_transfer_session`, where the error potentials follow the error
   relative to the *chosen* basket and the eye movements follow the robot's
   *position*. The calibration decoder is kept and its classes read as the seed
   relabels them; decoding the transfer epochs once gives ``transfer_confusion``
   (rows: basket reached, from the left; columns: decoded class).
5. **Learners**: for speed, the transfer epochs form a *pool of decoded outcomes per
   actual basket*, decoded once; each run's step draws the decoded class of the
   action it took from that basket's pool, without reuse within a run until the
   pool is exhausted (then the pool is reshuffled and drawn again)
   (:class:`PoolDecoder`). Learners know only ``confusion``.

A trained decoder is saved with :func:`save_trained_decoder` (skops, with its
channels and rate) and can be given back (:func:`load_trained_decoder`); data on
another channel set or rate are refused with a one-line
:class:`~neurocoach._validate.InputError`.

:func:`simulate_transfer_session` is the EEG layer's
:func:`~neurocoach.eeg.simulate_seed001.simulate_seed001_transfer`.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Any

import mne
import numpy as np
from sklearn.pipeline import Pipeline
from threadpoolctl import threadpool_limits

from neurocoach._random import keyed_generator
from neurocoach._validate import InputError, check_int, check_option
from neurocoach.eeg.decoders import make_classifier
from neurocoach.eeg.erp_features import TimeWindowSamples
from neurocoach.eeg.evaluation import cross_validate
from neurocoach.eeg.filters import bandpass_raw, notch_raw
from neurocoach.eeg.montages import (
    SEED001_BIPOLAR_PAIRS,
    SEED001_CHANNELS,
    BipolarMontage,
)
from neurocoach.eeg.persistence import load_detector, save_detector
from neurocoach.eeg.simulate_seed001 import (
    SEED001_DEFAULT,
    draw_session,
    draw_subject_seed001,
    seed001_epochs,
    simulate_seed001,
    simulate_seed001_transfer,
)
from neurocoach.learn.basket_learners import N_BASKETS, check_confusion

logger = logging.getLogger(__name__)

__all__ = [
    "EPOCH_TMIN_S",
    "SIM_PARTICIPANTS",
    "SIM_SIZES",
    "PoolDecoder",
    "TrainedDecoder",
    "decode_epochs",
    "held_out_confusion",
    "load_trained_decoder",
    "make_seed001_decoder",
    "prepare_recording",
    "save_trained_decoder",
    "simulate_participant",
    "simulate_transfer_session",
    "train_decoder",
    "transfer_epochs",
]

#: Simulated participants: simulator SNR (multiplies the ErrP and the lateralised
#: component) and the basket (1-5 from the left) chosen in the transfer task. The SNRs
#: are chosen so that both decode above chance at the small size and P1 better than
#: P2 (the simulator's default, SNR 1, decoded five classes at chance: 17 % with 60
#: ERPs per class); they are not fitted to the seed's tables.
SIM_PARTICIPANTS: dict[str, dict[str, float | int]] = {
    "P1": {"snr": 8.0, "chosen_basket": 4},
    "P2": {"snr": 5.0, "chosen_basket": 1},
}
#: Trials of 5 sequences x 10 movements per experiment, and learner runs.
SIM_SIZES: dict[str, dict[str, int]] = {
    "small": {"calibration_trials": 6, "transfer_trials": 4, "runs": 100},
    "paper": {"calibration_trials": 12, "transfer_trials": 12, "runs": 1000},
}
EPOCH_TMIN_S = -0.2
_FILTERS = {"notch": "mains and harmonics, MNE FIR", "band_hz": [0.5, 10.0],
            "type": "Butterworth order 4, causal", "reference": "common average"}


# ---------------------------------------------------------------------------------------
# the transfer session
# ---------------------------------------------------------------------------------------


# the transfer session is simulate_seed001_transfer in the EEG layer's simulator
simulate_transfer_session = simulate_seed001_transfer


# ---------------------------------------------------------------------------------------
# decoding
# ---------------------------------------------------------------------------------------


def prepare_recording(raw: mne.io.BaseRaw) -> mne.io.BaseRaw:
    """The seed's recording-level steps: mains notch, causal 0.5-10 Hz, CAR (a copy)."""
    x = notch_raw(raw, raw.info.get("line_freq") or 50.0)
    x = bandpass_raw(x, 0.5, 10.0, causal=True, order=4)
    x.set_eeg_reference("average", projection=False, verbose="error")
    return x


@dataclass
class TrainedDecoder:
    """A fitted seed-001 decoder and what it needs from the data it decodes.

    Attributes
    ----------
    pipeline : sklearn.pipeline.Pipeline
        Epochs ``(n, len(channels), n_times)`` -> class 0-4 (Left-2..Right-2).
    channels : list of str
        Recording channels the pipeline was trained on, in order.
    sfreq_hz : float
    epoch_tmin_s : float
    n_times : int
    """

    pipeline: Pipeline
    channels: list[str]
    sfreq_hz: float
    epoch_tmin_s: float
    n_times: int


def make_seed001_decoder(channels: list[str], sfreq_hz: float,
                         epoch_tmin_s: float = EPOCH_TMIN_S, random_state: int = 0,
                         classifier: str = "adaboost_ft") -> Pipeline:
    """Bipolar derivations, 0.15-0.7 s at 64 Hz, AdaBoost over functional trees.

    Input: epochs ``(n_epochs, len(channels), n_times)``, volts. ``classifier`` names
    another of :func:`~neurocoach.eeg.decoders.make_classifier`'s on the same features
    (``"lda_shrinkage"``: ours, a hundred times faster to decide).
    """
    clf = make_classifier(classifier, **({"random_state": random_state}
                                         if classifier == "adaboost_ft" else {}))
    return Pipeline([("bipolar", BipolarMontage(list(channels), SEED001_BIPOLAR_PAIRS)),
                     ("window", TimeWindowSamples(sfreq_hz, epoch_tmin_s))] + clf.steps)


def train_decoder(raw: mne.io.BaseRaw, rng: np.random.Generator, n_splits: int = 10
                  ) -> tuple[TrainedDecoder, np.ndarray]:
    """Cross-validate and fit the seed's decoder on a calibration recording.

    Parameters
    ----------
    raw : mne.io.BaseRaw
        A seed-001 calibration recording (annotations of
        :data:`~neurocoach.eeg.simulate_seed001.SEED001_EVENT_LABELS`).
    rng : numpy.random.Generator
        Seeds the folds.
    n_splits : int
        Folds of the stratified cross-validation (the seed's 10).

    Returns
    -------
    decoder : TrainedDecoder
        Refitted on all epochs.
    confusion : ndarray, shape (5, 5)
        Cross-validated confusion, fractions (rows true class, columns decoded).
    """
    prepared = prepare_recording(raw)
    X, y, t0 = seed001_epochs(prepared, tmin_s=EPOCH_TMIN_S)
    if np.unique(y).size != N_BASKETS:
        raise InputError("the calibration recording must hold all five baskets.")
    channels = [prepared.ch_names[i] for i in mne.pick_types(prepared.info, eeg=True)]
    pipe = make_seed001_decoder(channels, prepared.info["sfreq"], t0,
                                random_state=int(rng.integers(2**31)))
    with threadpool_limits(1):  # many small fits: BLAS threads only contend
        res = cross_validate(pipe, X, y, n_splits=n_splits, rng=rng, bootstrap=False)
        pipe.fit(X, y)
    confusion = check_confusion("simulated calibration confusion",
                                np.asarray(res.confusion) / 100.0)
    return TrainedDecoder(pipe, channels, float(prepared.info["sfreq"]), t0, X.shape[2]), confusion


def held_out_confusion(decoder: TrainedDecoder, raw: mne.io.BaseRaw) -> np.ndarray:
    """Confusion (5, 5), fractions, of ``decoder`` on a calibration recording it never saw."""
    prepared = prepare_recording(raw)
    tmax = decoder.epoch_tmin_s + (decoder.n_times - 1) / decoder.sfreq_hz
    X, y, _ = seed001_epochs(prepared, tmin_s=decoder.epoch_tmin_s, tmax_s=tmax)
    channels = [prepared.ch_names[i] for i in mne.pick_types(prepared.info, eeg=True)]
    pred = decode_epochs(decoder, X, channels)
    counts = np.zeros((N_BASKETS, N_BASKETS))
    np.add.at(counts, (y, pred), 1)
    if (counts.sum(axis=1) == 0).any():
        raise InputError("the calibration recording must hold all five baskets.")
    return check_confusion("held-out calibration confusion",
                           counts / counts.sum(axis=1, keepdims=True))


def transfer_epochs(raw: mne.io.BaseRaw, decoder: TrainedDecoder
                    ) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Epochs of a transfer recording cut as the decoder's, and the basket each reached.

    Returns
    -------
    X : ndarray, shape (n_epochs, n_channels, n_times)
        After :func:`prepare_recording`; volts.
    baskets : ndarray of int, shape (n_epochs,)
        Basket reached, 0-4 from the left.
    channels : list of str
        Names of ``X``'s channels.
    """
    prepared = prepare_recording(raw)
    labels = sorted({d for d in prepared.annotations.description if d.startswith("basket")})
    if not labels:
        raise InputError("the transfer recording has no 'basket<b>/error<e>' annotations.")
    event_id = {d: i + 1 for i, d in enumerate(labels)}
    events, _ = mne.events_from_annotations(prepared, event_id=event_id, verbose="error")
    tmax = decoder.epoch_tmin_s + (decoder.n_times - 1) / decoder.sfreq_hz
    epochs = mne.Epochs(prepared, events, event_id, tmin=decoder.epoch_tmin_s, tmax=tmax,
                        baseline=None, picks="eeg", preload=True, reject_by_annotation=False,
                        verbose="error")
    names = {v: k for k, v in event_id.items()}
    baskets = np.array([int(names[c].split("/")[0][len("basket"):]) - 1
                        for c in epochs.events[:, 2]])
    return epochs.get_data(copy=False), baskets, list(epochs.ch_names)


def decode_epochs(decoder: TrainedDecoder, X: np.ndarray, channels: list[str]) -> np.ndarray:
    """Decoded class (0-4) of every epoch; refuses data on other channels or rates.

    Parameters
    ----------
    decoder : TrainedDecoder
    X : ndarray, shape (n_epochs, n_channels, n_times)
    channels : list of str
        Names of ``X``'s channels, in order.

    Returns
    -------
    ndarray of int, shape (n_epochs,)
    """
    if list(channels) != list(decoder.channels):
        missing = [c for c in decoder.channels if c not in channels]
        detail = (f"missing {missing[:3]}" if missing else "in another order or with extras")
        raise InputError(f"the decoder was trained on {len(decoder.channels)} channels "
                         f"{decoder.channels[:4]}...; these data have {len(channels)} "
                         f"({detail}); record or pick the decoder's channels.")
    X = np.asarray(X)
    if X.ndim != 3 or X.shape[2] != decoder.n_times:
        raise InputError(f"epochs must have shape (n, {len(channels)}, {decoder.n_times}); "
                         f"got {X.shape}.")
    return np.asarray(decoder.pipeline.predict(X), dtype=int)


def save_trained_decoder(path, decoder: TrainedDecoder):
    """Write ``decoder`` as a skops detector file
    (:func:`~neurocoach.eeg.persistence.save_detector`).

    Returns the path written; refuses to overwrite.
    """
    return save_detector(path, decoder.pipeline, channels=decoder.channels,
                         sfreq_hz=decoder.sfreq_hz, filters=_FILTERS, task="errp5",
                         classes=list(range(N_BASKETS)))


def load_trained_decoder(path, channels=SEED001_CHANNELS,
                         sfreq_hz: float = 256.0) -> TrainedDecoder:
    """Load a five-class detector for recordings with ``channels`` at ``sfreq_hz``.

    The file must have been written by :func:`~neurocoach.eeg.persistence.save_detector`
    for epochs of exactly these channels (same order) and rate; anything else is
    refused with an :class:`~neurocoach._validate.InputError` naming both channel sets.
    Epoch limits come from the pipeline's ``window`` step when it has one, else
    -0.2 s to one sample short of 1 s.
    """
    pipeline, header = load_detector(path, channels=list(channels), sfreq_hz=sfreq_hz)
    if header.get("task") != "errp5":
        raise InputError(f"{path}: a {header.get('task')!r} detector; seed 001 needs a "
                         "five-class ('errp5') one.")
    window = getattr(pipeline, "named_steps", {}).get("window")
    tmin = float(getattr(window, "epoch_tmin_s", EPOCH_TMIN_S))
    n_times = int(getattr(window, "n_times_in_", round((1.0 - tmin) * sfreq_hz)))
    return TrainedDecoder(pipeline, list(channels), float(sfreq_hz), tmin, n_times)


class PoolDecoder:
    """Decoded outcomes of a pre-decoded pool, drawn per run without reuse.

    Each basket has a pool of decoded classes (its transfer epochs, decoded once).
    Run ``i``'s ``j``-th action on basket ``b`` takes the ``j``-th entry of a random
    permutation of ``b``'s pool drawn for that run; when a run has used a basket's whole
    pool, a fresh permutation is drawn (reuse only then).

    Parameters
    ----------
    pools : sequence of 5 arrays of int
        Decoded classes (0-4) of the transfer epochs of each basket (0-4).
    n_runs : int
    rng : numpy.random.Generator
        Draws the permutations.
    """

    def __init__(self, pools, n_runs: int, rng: np.random.Generator) -> None:
        if len(pools) != N_BASKETS or any(len(p) == 0 for p in pools):
            raise InputError("every basket needs a non-empty pool of decoded epochs.")
        self._pools = [np.asarray(p, dtype=int) for p in pools]
        self._rng = rng
        self._n_runs = check_int("n_runs", n_runs, min_value=1)
        self._perm = [np.stack([rng.permutation(p.size) for _ in range(n_runs)])
                      for p in self._pools]
        self._used = np.zeros((n_runs, N_BASKETS), dtype=int)
        self.reused = 0

    def __call__(self, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Decoded classes (n_runs,) of ``actions`` (n_runs,); ``rng`` is not used."""
        actions = np.asarray(actions, dtype=int)
        if actions.shape != (self._n_runs,):
            raise InputError(f"actions must have shape ({self._n_runs},); got {actions.shape}.")
        out = np.empty(self._n_runs, dtype=int)
        for b in range(N_BASKETS):
            runs = np.flatnonzero(actions == b)
            if not runs.size:
                continue
            size = self._pools[b].size
            pos = self._used[runs, b] % size
            fresh = runs[(pos == 0) & (self._used[runs, b] > 0)]
            for r in fresh:  # pool exhausted in this run: reshuffle
                self._perm[b][r] = self._rng.permutation(size)
            self.reused += int(fresh.size)
            out[runs] = self._pools[b][self._perm[b][runs, pos]]
            self._used[runs, b] += 1
        return out


# ---------------------------------------------------------------------------------------
# one participant
# ---------------------------------------------------------------------------------------


def simulate_participant(participant: str, size: str, rng_seed: int,
                         chosen_basket: int | None = None, *,
                         calibration_trials: int | None = None,
                         transfer_trials: int | None = None,
                         decoder: TrainedDecoder | None = None) -> dict[str, Any]:
    """Simulate one participant's two experiments and decode the transfer once.

    Parameters
    ----------
    participant : {"P1", "P2"}
    size : {"small", "paper"}
    rng_seed : int
        Streams ``SeedSequence(rng_seed, spawn_key=(2, i, s))`` for the participant
        ``i`` and stream ``s`` (0 subject, 1 calibration, 2 decoder, 3 transfer, 4 the
        held-out calibration session of a given ``decoder``).
    chosen_basket : int, optional
        Overrides the participant's chosen basket (1-5).
    calibration_trials, transfer_trials : int, optional
        Override the size's trials (5 sequences x 10 movements) per experiment.
    decoder : TrainedDecoder, optional
        A decoder trained elsewhere (e.g. :func:`load_trained_decoder`): it is not
        retrained; ``confusion`` is then its confusion on a first experiment simulated
        in a session of its own (stream 4, never the stream-1 session a decoder saved
        by a run with the same seed was trained on) instead of the 10-fold
        cross-validation of a fresh decoder.

    Returns
    -------
    dict
        ``params`` (the simulated participant), ``chosen_basket`` (1-based),
        ``confusion`` (5, 5) and ``transfer_confusion`` (5, 5) fractions, ``pools``
        (5 arrays of decoded classes), ``decoder`` (the :class:`TrainedDecoder`),
        ``confusion_source``, ``n_calibration_epochs``, ``n_transfer_epochs``,
        ``calibration_balanced_accuracy``.
    """
    check_option("participant", participant, tuple(SIM_PARTICIPANTS))
    sizes = dict(SIM_SIZES[check_option("size", size, tuple(SIM_SIZES))])
    if calibration_trials is not None:
        sizes["calibration_trials"] = check_int("calibration_trials", calibration_trials,
                                                min_value=2)
    if transfer_trials is not None:
        sizes["transfer_trials"] = check_int("transfer_trials", transfer_trials, min_value=1)
    spec = SIM_PARTICIPANTS[participant]
    chosen = int(spec["chosen_basket"]) if chosen_basket is None else chosen_basket
    chosen = check_int("target", chosen, min_value=1, max_value=N_BASKETS)
    i = tuple(SIM_PARTICIPANTS).index(participant)
    streams = [keyed_generator(rng_seed, 2, i, s) for s in range(4)]
    base = dataclasses.replace(SEED001_DEFAULT, snr=float(spec["snr"]))
    person = draw_subject_seed001(streams[0], base)
    calib_session = draw_session(streams[0], person)
    transfer_session = draw_session(streams[0], person)
    if decoder is None:
        raw_cal = simulate_seed001(streams[1], calib_session,
                                   n_runs=sizes["calibration_trials"])
        decoder, confusion = train_decoder(raw_cal, streams[2])
        confusion_source = "10-fold stratified CV of the seed's decoder"
    else:
        # a session of its own (stream 4): a decoder from an earlier run with the same
        # seed was trained on stream 1's session, which would not be held out
        held_out = keyed_generator(rng_seed, 2, i, 4)
        raw_cal = simulate_seed001(held_out, draw_session(held_out, person),
                                   n_runs=sizes["calibration_trials"])
        confusion = held_out_confusion(decoder, raw_cal)
        confusion_source = "held-out predictions of the given decoder"
    raw_tr = simulate_transfer_session(streams[3], transfer_session, chosen,
                                       n_trials=sizes["transfer_trials"])
    X, baskets, channels = transfer_epochs(raw_tr, decoder)
    decoded = decode_epochs(decoder, X, channels)
    pools = [decoded[baskets == b] for b in range(N_BASKETS)]
    transfer = np.stack([np.bincount(p, minlength=N_BASKETS) / p.size for p in pools])
    cv_acc = float(np.mean(np.diag(confusion)))
    logger.info("simulated %s: calibration balanced accuracy %.3f", participant, cv_acc)
    return {"params": {"snr": float(spec["snr"]), "errp_amplitudes_uv":
                       list(person.errp_amplitudes_uv), "lateral_uv": person.lateral_uv,
                       "eog_uv_per_basket": person.eog_uv_per_basket,
                       "aperiodic_rms_uv": person.aperiodic_rms_uv},
            "chosen_basket": chosen, "confusion": confusion,
            "transfer_confusion": check_confusion("simulated transfer confusion", transfer),
            "pools": pools, "decoder": decoder, "confusion_source": confusion_source,
            "n_calibration_epochs": int(sum(d != "countdown"
                                            for d in raw_cal.annotations.description)),
            "n_transfer_epochs": int(baskets.size), "calibration_balanced_accuracy": cv_acc}

