"""A decoder channel whose errors come from the closed loop's simulated EEG and detectors.

The learner comparison (:mod:`neurocoach.learn.compare`) decodes every throw through a
*channel*. The binary channel flips outcomes at fixed rates; this one makes the errors
the closed loop of seed 000 makes (:mod:`neurocoach.experiments.seed000.study`):

1. **A person.** One simulated brain (:func:`~neurocoach.eeg.simulate.draw_subject`
   around the default parameters): ERD/ERS while throwing, an ErrP after every failure
   the person sees.
2. **Calibration** (the offline phase, as :func:`neurocoach.experiments.seed000.study.calibrate`
   does it): ``n_calibration_trials`` simulated trials, a ``failure_share`` of them
   failures; the ERD/ERS and ErrP detectors of
   :func:`~neurocoach.eeg.detectors.make_detector_pair` are cross-validated (5 folds:
   the sensitivity and specificity a practitioner would know, and what the noise-aware
   reward models are given) and then fitted on all of them.
3. **Pools.** ``n_pool_trials`` fresh trials of a true success and as many of a true
   failure are simulated and decoded once by
   :class:`~neurocoach.bci.feedback.FeedbackDecoder` with seed 000's rule: no ERD/ERS
   detected -> the trial is *unused*; else ErrP -> failure, no ErrP -> success.
4. **Decoding a throw.** The comparison hands the channel each throw's true outcome and
   its uniform decoder-error draw ``u`` (from the stream keyed by run, state, action
   and ``t``); the decoded outcome is pool trial ``floor(u * n_pool_trials)`` of the
   throw's true class. The same throw is decoded the same way for every learner
   (common random numbers), as with the binary channel.

Measured confusion (:attr:`EEGChannel.metrics`, written to ``compare.json``): on the
pools, among used trials, ``errp_sensitivity`` = P(decoded failure | failure) and
``errp_specificity`` = P(decoded success | success) (seed 000's convention: the ErrP is
the positive class), their mean ``balanced_accuracy`` (the rows' ``decoder_accuracy``),
and the share of trials of each class that are used (ERD/ERS detected).

The comparison's throws are thrown by the robot (or the expert) and judged by the
person's ErrP; the channel simulates seed 000's whole protocol for each throw, ERD/ERS
included, so a throw is unused whenever the ERD/ERS detector misses.

Streams (children of ``SeedSequence(rng_seed)``, under the caller's ``kind``): the
person ``(kind, 0)``, calibration trials ``(kind, 1)``, cross-validation folds
``(kind, 2, 0 | 1)``, the success pool ``(kind, 3)``, the failure pool ``(kind, 4)``.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import Any

import numpy as np

from neurocoach._random import keyed_generator
from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.bci.feedback import FeedbackDecoder
from neurocoach.bci.protocol import TrialEvents
from neurocoach.eeg import detectors as det
from neurocoach.eeg.simulate import DEFAULT_PARAMS, draw_subject, simulate_trials

logger = logging.getLogger(__name__)

__all__ = ["EEGChannelConfig", "EEGChannel", "decode_pool", "build_eeg_channel"]

#: Pool codes: a decoded success, a decoded failure, a trial left unused.
SUCCESS, FAILURE, UNUSED = 1, 0, -1


@dataclass(frozen=True)
class EEGChannelConfig:
    """Parameters of the EEG channel.

    Parameters
    ----------
    detectors : {"ours", "paper"}, default "ours"
        The detector pair (:data:`neurocoach.eeg.detectors.DETECTOR_PAIRS`).
    n_calibration_trials : int, default 400
        Calibration trials (the closed loop's small preset).
    failure_share : float, default 0.5
        Share of failures among the calibration trials.
    n_pool_trials : int, default 1000
        Decoded trials per true class.
    cv_folds : int, default 5
    """

    detectors: str = "ours"
    n_calibration_trials: int = 400
    failure_share: float = 0.5
    n_pool_trials: int = 1000
    cv_folds: int = 5

    def __post_init__(self) -> None:
        check_option("detectors", self.detectors, det.DETECTOR_PAIRS)
        check_int("n_calibration_trials", self.n_calibration_trials, min_value=20)
        check_float("failure_share", self.failure_share, min_value=0.0, max_value=1.0,
                    min_inclusive=False, max_inclusive=False)
        check_int("n_pool_trials", self.n_pool_trials, min_value=10)
        check_int("cv_folds", self.cv_folds, min_value=2)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


def decode_pool(decoder: FeedbackDecoder, trials: np.ndarray, params=DEFAULT_PARAMS
                ) -> np.ndarray:
    """Decode simulated trials with seed 000's rule; return pool codes, shape (n_trials,).

    Parameters
    ----------
    decoder : FeedbackDecoder
        Fitted detectors.
    trials : ndarray of shape (n_trials, n_channels, n_times)
        Whole simulated trials (volts), as :func:`~neurocoach.eeg.simulate.simulate_trials`
        returns them.
    params : EEGSimulatorParams
        The trials' timeline.

    Returns
    -------
    ndarray of int8
        :data:`SUCCESS` (no ErrP), :data:`FAILURE` (ErrP) or :data:`UNUSED` (no ERD/ERS).
    """
    trials = np.asarray(trials, dtype=float)
    if trials.ndim != 3:
        raise InputError(f"trials must have shape (n_trials, n_channels, n_times); got "
                         f"{trials.shape}.")
    events = TrialEvents.from_params(params)
    feedback = decoder.decode_windows(trials[:, :, events.erd_window(params.sfreq_hz)],
                                      trials[:, :, events.errp_input(params.sfreq_hz)])
    return np.array([UNUSED if f.success is None else (SUCCESS if f.success else FAILURE)
                     for f in feedback], dtype=np.int8)


class EEGChannel:
    """Decoded outcomes drawn from pools of decoded simulated trials.

    Parameters
    ----------
    success_pool, failure_pool : ndarray of int, shape (n_pool,)
        Pool codes (:func:`decode_pool`) of trials of a true success and of a true
        failure; the same length.
    false_alarm, miss : float
        The rates given to the noise-aware reward models (from the calibration's
        cross-validation): ``e+`` = P(ErrP | success), ``e-`` = P(no ErrP | failure).
    metrics : dict, optional
        What to report (calibration and configuration); the measured confusion is added.

    Attributes
    ----------
    name : str
        ``"eeg"``.
    accuracy : float
        The measured balanced accuracy on the pools' used trials.
    drops_trials : bool
        True: a trial whose ERD/ERS is missed is unused.
    metrics : dict
    """

    name = "eeg"
    drops_trials = True

    def __init__(self, success_pool, failure_pool, false_alarm: float, miss: float,
                 metrics: dict | None = None) -> None:
        self.success_pool = np.asarray(success_pool, dtype=np.int8)
        self.failure_pool = np.asarray(failure_pool, dtype=np.int8)
        if (self.success_pool.ndim != 1 or self.success_pool.shape != self.failure_pool.shape
                or len(self.success_pool) == 0):
            raise InputError("success_pool and failure_pool must be 1-D and of one length; got "
                             f"{self.success_pool.shape} and {self.failure_pool.shape}.")
        for pool in (self.success_pool, self.failure_pool):
            if not np.all(np.isin(pool, (SUCCESS, FAILURE, UNUSED))):
                raise InputError("pool codes must be 1 (success), 0 (failure) or -1 (unused).")
        self.false_alarm = check_float("false_alarm", false_alarm, min_value=0.0, max_value=1.0)
        self.miss = check_float("miss", miss, min_value=0.0, max_value=1.0)
        if self.false_alarm + self.miss >= 1.0:
            raise InputError(f"the detectors' cross-validated false_alarm + miss must be below 1 "
                             f"(better than chance); got {self.false_alarm:g} + {self.miss:g}.")
        measured = self.measured_confusion()
        self.accuracy = measured["balanced_accuracy"]
        self.metrics = {**(metrics or {}), "measured": measured,
                        "reward_model_rates": {"false_alarm": self.false_alarm,
                                               "miss": self.miss}}

    @property
    def n_pool(self) -> int:
        return len(self.success_pool)

    def measured_confusion(self) -> dict[str, float]:
        """The pools' confusion among used trials and their used shares."""
        s_used = self.success_pool != UNUSED
        f_used = self.failure_pool != UNUSED
        if not s_used.any() or not f_used.any():
            raise InputError("the ERD/ERS detector left every trial of a pool unused.")
        specificity = float(np.mean(self.success_pool[s_used] == SUCCESS))
        sensitivity = float(np.mean(self.failure_pool[f_used] == FAILURE))
        return {"errp_sensitivity": sensitivity, "errp_specificity": specificity,
                "balanced_accuracy": 0.5 * (sensitivity + specificity),
                "false_alarm": 1.0 - specificity, "miss": 1.0 - sensitivity,
                "used_share_success": float(s_used.mean()),
                "used_share_failure": float(f_used.mean()),
                "n_pool_trials": self.n_pool}

    def decode(self, success, error_draw) -> tuple[np.ndarray, np.ndarray]:
        """Decoded outcomes and whether each trial is used, each bool of shape (n,).

        Parameters
        ----------
        success : array-like of bool, shape (n,)
            True outcomes.
        error_draw : array-like of float in [0, 1), shape (n,)
            Each throw's uniform draw: it picks the pool trial that decodes the throw.
        """
        success = np.asarray(success, dtype=bool)
        u = np.asarray(error_draw, dtype=float)
        if u.shape != success.shape or np.any((u < 0) | (u >= 1)):
            raise InputError(f"error_draw must be uniforms in [0, 1) of shape {success.shape}.")
        index = np.minimum((u * self.n_pool).astype(np.int64), self.n_pool - 1)
        code = np.where(success, self.success_pool[index], self.failure_pool[index])
        return code == SUCCESS, code != UNUSED

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "decoder_accuracy": self.accuracy, **self.metrics}

    def __repr__(self) -> str:
        return (f"EEGChannel(balanced_accuracy={self.accuracy:.3f}, n_pool={self.n_pool}, "
                f"false_alarm={self.false_alarm:.3f}, miss={self.miss:.3f})")


def build_eeg_channel(config: EEGChannelConfig, rng_seed: int, kind: int) -> EEGChannel:
    """Calibrate the detectors on a simulated person and decode the pools once.

    Parameters
    ----------
    config : EEGChannelConfig
    rng_seed, kind : int
        The run's seed and the key of the channel's streams.

    Returns
    -------
    EEGChannel
    """
    brain = draw_subject(keyed_generator(rng_seed, kind, 0), DEFAULT_PARAMS)
    rng = keyed_generator(rng_seed, kind, 1)
    n = config.n_calibration_trials
    failed = rng.random(n) < config.failure_share
    trials = simulate_trials(np.ones(n, bool), failed, rng, brain)
    X_erd, y_erd = det.erd_epochs(trials, DEFAULT_PARAMS)
    X_errp, y_errp = det.errp_epochs(trials, failed, DEFAULT_PARAMS)
    erd, errp = det.make_detector_pair(config.detectors)
    cv = {}
    for i, (name, pipe, X, y) in enumerate((("erd", erd, X_erd, y_erd),
                                            ("errp", errp, X_errp, y_errp))):
        scores = det.cross_validate_detector(pipe, X, y, config.cv_folds,
                                             rng=keyed_generator(rng_seed, kind, 2, i))
        cv[name] = {k: scores[k] for k in ("accuracy", "sensitivity", "specificity")}
    if cv["errp"]["sensitivity"] + cv["errp"]["specificity"] <= 1.0:
        raise InputError(
            "the ErrP detector is no better than chance in calibration (cross-validated "
            f"sensitivity {cv['errp']['sensitivity']:.3f}, specificity "
            f"{cv['errp']['specificity']:.3f}), so the noise-aware rewards cannot be built; "
            f"use more calibration trials than n_calibration_trials={n}.")
    decoder = FeedbackDecoder(erd.fit(X_erd, y_erd), errp.fit(X_errp, y_errp))
    pools = []
    for key, failure in ((3, False), (4, True)):
        g = keyed_generator(rng_seed, kind, key)
        m = config.n_pool_trials
        pools.append(decode_pool(decoder, simulate_trials(np.ones(m, bool), np.full(m, failure),
                                                          g, brain)))
    channel = EEGChannel(pools[0], pools[1], false_alarm=1.0 - cv["errp"]["specificity"],
                         miss=1.0 - cv["errp"]["sensitivity"],
                         metrics={"config": config.to_dict(), "calibration_cv": cv,
                                  "calibration_failure_share": float(failed.mean())})
    logger.info("EEG channel: %r (calibration CV %s)", channel, cv)
    return channel
