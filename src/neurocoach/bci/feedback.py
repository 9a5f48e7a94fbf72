"""From one trial's EEG to the learner's reward: seed 000's hybrid BCI decision.

The decision of seed 000 (sections II.C and III.A): when ERD/ERS marks a throw, the
system waits 800 ms for an ErrP. An ErrP means the thrower saw a failure (a penalty); no
ErrP means success (a reward); when no ERD/ERS is detected the ErrP is not analysed and
the trial is not used.

:class:`FeedbackDecoder` holds the two fitted detectors and cuts each detector's input
out of a :class:`~neurocoach.bci.source.TrialRecording` by the trial's own markers, so a
live stream only has to supply recordings as the simulator does.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.pipeline import Pipeline

from neurocoach.bci import readout
from neurocoach.bci.source import TrialRecording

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


def through_steps(detector, X: np.ndarray) -> tuple[object, np.ndarray]:
    """A fitted pipeline's transforms applied to ``X``; its final estimator and the result.

    What ``Pipeline.predict`` and its kin do first (each step's ``transform`` in turn),
    called step by step: the same arrays, without the Pipeline's own per-call
    bookkeeping, about 0.5 ms of each live decision's ERD/ERS and ErrP calls here; a
    ``StandardScaler`` step from its fitted attributes where the input is checked
    (:func:`neurocoach.bci.readout.transform`). A detector that is no Pipeline comes back
    as it is, with ``X``.

    Parameters
    ----------
    detector : fitted sklearn estimator or Pipeline
    X : ndarray, shape (n_epochs, n_channels, n_times)

    Returns
    -------
    final : fitted sklearn estimator
    Xt : ndarray
        ``X`` through every step but the last.
    """
    if not isinstance(detector, Pipeline):
        return detector, X
    for _, step in detector.steps[:-1]:
        if step is not None and step != "passthrough":
            X = readout.transform(step, X)
    return detector.steps[-1][1], X


def errp_probability(detector, X: np.ndarray) -> np.ndarray:
    """Return the detector's probability of the error class, shape (n_epochs,).

    Uses ``predict_proba`` where the detector has it, else the logistic of
    ``decision_function`` (a score in (0, 1) that crosses 0.5 at the SVM's boundary).
    """
    final, Xt = through_steps(detector, X)
    return readout.error_probability(final, Xt)


class FeedbackDecoder:
    """Decode trials with fitted ERD/ERS and ErrP detectors.

    Parameters
    ----------
    erd_detector, errp_detector : fitted scikit-learn classifiers
        Positive class 1 = ERD/ERS present / ErrP present. The ERD/ERS detector takes
        the motor planning and execution window, shape (n, n_channels, n_mpe); the ErrP
        detector the trial up to the end of the 800 ms wait (see
        :meth:`neurocoach.bci.protocol.TrialEvents.errp_input`).
    """

    def __init__(self, erd_detector, errp_detector) -> None:
        self.erd_detector = erd_detector
        self.errp_detector = errp_detector

    def decode(self, recordings: Sequence[TrialRecording]) -> list[Feedback]:
        """Decode recordings, each from its own samples and markers only.

        Decoding several at once gives what decoding them one at a time gives; it is
        a speed-up. All recordings must share window lengths (one protocol).
        """
        erd_x = np.stack([r.eeg_v[:, r.events.erd_window(r.sfreq_hz)] for r in recordings])
        errp_x = np.stack([r.eeg_v[:, r.events.errp_input(r.sfreq_hz)] for r in recordings])
        return self.decode_windows(erd_x, errp_x)

    def decode_windows(self, erd_x: np.ndarray, errp_x: np.ndarray) -> list[Feedback]:
        """Decode already-cut detector inputs, shapes (n, n_channels, n_times)."""
        final, erd_xt = through_steps(self.erd_detector, erd_x)
        erd = readout.predict(final, erd_xt).astype(bool)
        p_error = errp_probability(self.errp_detector, errp_x)
        # the detector's own decision, without running it twice: predict_proba's argmax
        # and the decision function's sign both fall on 0.5 (an exact tie, p = 0.5, is
        # no ErrP here, where an SVM's own predict would say ErrP)
        errp = p_error > 0.5
        out = []
        for found, p, err in zip(erd, p_error, errp):
            if not found:
                out.append(Feedback(False, None, None, None))
            else:
                out.append(Feedback(True, float(p), bool(err), PENALTY if err else REWARD))
        return out
