"""From one trial's EEG to the learner's reward: seed 000's hybrid BCI decision.

The decision of seed 000 (sections II.C and III.A): when ERD/ERS marks a throw, the
system waits 800 ms for an ErrP. An ErrP means the thrower saw a failure (a penalty); no
ErrP means success (a reward); when no ERD/ERS is detected the ErrP is not analysed and
the trial is not used.

:class:`FeedbackDecoder` holds the two fitted detectors and the function that cuts a
detector's input out of a trial, so a live stream only has to supply the same trial
array (channels x samples up to the decision point) that the simulator supplies.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

REWARD = 1.0
PENALTY = -1.0


@dataclass(frozen=True)
class Feedback:
    """What the BCI decoded from one trial.

    Attributes
    ----------
    erd_detected : bool
        ERD/ERS found in the motor planning and execution window: a throw happened.
    errp_probability : float or None
        The ErrP detector's probability of an error (None when ERD/ERS was not found).
    errp_detected : bool or None
        ErrP decision (None when ERD/ERS was not found).
    reward : float or None
        ``+1.0`` (no ErrP: success), ``-1.0`` (ErrP: failure) or None (trial not used).
    """

    erd_detected: bool
    errp_probability: float | None
    errp_detected: bool | None
    reward: float | None

    @property
    def success(self) -> bool | None:
        """The decoded outcome, or None when the trial is not used."""
        return None if self.reward is None else self.reward > 0


def errp_probability(detector, X: np.ndarray) -> np.ndarray:
    """Return the detector's probability of the error class, shape (n_epochs,).

    Uses ``predict_proba`` where the detector has it, else the logistic of
    ``decision_function`` (a score in (0, 1) that crosses 0.5 at the SVM's boundary).
    """
    if hasattr(detector, "predict_proba"):
        try:
            return detector.predict_proba(X)[:, 1]
        except AttributeError:  # SVC(probability=False) exposes the name but refuses
            pass
    return 1.0 / (1.0 + np.exp(-detector.decision_function(X)))


class FeedbackDecoder:
    """Decode trials with fitted ERD/ERS and ErrP detectors.

    Parameters
    ----------
    erd_detector, errp_detector : fitted scikit-learn classifiers
        Positive class 1 = ERD/ERS present / ErrP present.
    erd_input, errp_input : callable
        ``f(trials) -> X``: cut each detector's input from whole trials of shape
        (n_trials, n_channels, n_times).
    """

    def __init__(
        self,
        erd_detector,
        errp_detector,
        erd_input: Callable[[np.ndarray], np.ndarray],
        errp_input: Callable[[np.ndarray], np.ndarray],
    ) -> None:
        self.erd_detector = erd_detector
        self.errp_detector = errp_detector
        self.erd_input = erd_input
        self.errp_input = errp_input

    def decode(self, trials: np.ndarray) -> list[Feedback]:
        """Decode whole trials of shape (n_trials, n_channels, n_times).

        Each trial is decoded from its own samples only, exactly as one trial at a
        time; passing several is a speed-up.
        """
        trials = np.asarray(trials)
        if trials.ndim == 2:
            trials = trials[None]
        erd = self.erd_detector.predict(self.erd_input(trials)).astype(bool)
        p_error = errp_probability(self.errp_detector, self.errp_input(trials))
        errp = self.errp_detector.predict(self.errp_input(trials)).astype(bool)
        out = []
        for found, p, err in zip(erd, p_error, errp):
            if not found:
                out.append(Feedback(False, None, None, None))
            else:
                out.append(Feedback(True, float(p), bool(err), PENALTY if err else REWARD))
        return out
