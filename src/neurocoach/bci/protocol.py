"""Seed 000's online trial protocol as events in time.

One online trial (seed 000, Fig. 3(b), section III.A):

============  ========  ==========================================================
phase         duration  what happens
============  ========  ==========================================================
fixation      1.0 s     a fixation cross; the rest window for ERD/ERS calibration
mpe           1.0 s     motor planning and execution: the throw, with ERD/ERS
flight        0.8 s     the ball flies; an ErrP if the thrower sees a failure
decide        0.65 s    ErrP detection and the SAPM update, the thrower at rest
============  ========  ==========================================================

The loop is written against these events, not against the simulator: a live source
(a Lab Streaming Layer marker stream beside the EEG stream) supplies the same
``TrialEvents`` with times from its own clock.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PHASES = ("fixation", "mpe", "flight", "decide")


@dataclass(frozen=True)
class TrialTimeline:
    """Phase durations of one online trial, in seconds (seed 000's defaults)."""

    fixation_s: float = 1.0
    mpe_s: float = 1.0
    flight_s: float = 0.8
    decide_s: float = 0.65

    @property
    def duration_s(self) -> float:
        return self.fixation_s + self.mpe_s + self.flight_s + self.decide_s

    def onsets_s(self) -> dict[str, float]:
        """Return each phase's onset relative to the trial start, in seconds."""
        durations = (self.fixation_s, self.mpe_s, self.flight_s, self.decide_s)
        starts = np.concatenate([[0.0], np.cumsum(durations)[:-1]])
        return dict(zip(PHASES, starts.tolist()))

    def window_samples(self, phase: str, sfreq_hz: float) -> slice:
        """Return the sample range of ``phase`` within a trial sampled at ``sfreq_hz``."""
        onset = self.onsets_s()[phase]
        duration = getattr(self, f"{phase}_s")
        start = int(round(onset * sfreq_hz))
        return slice(start, start + int(round(duration * sfreq_hz)))


@dataclass(frozen=True)
class TrialEvents:
    """The markers of one trial on a source's clock, in seconds.

    ``release_s`` is when the ball left the hand (the system starts waiting 800 ms for
    an ErrP from the ERD/ERS onset; in the simulator both coincide with the MPE end).
    """

    trial_start_s: float
    mpe_onset_s: float
    release_s: float
    flight_end_s: float
    decision_s: float

    @classmethod
    def from_timeline(cls, timeline: TrialTimeline, trial_start_s: float) -> TrialEvents:
        onsets = timeline.onsets_s()
        return cls(
            trial_start_s=trial_start_s,
            mpe_onset_s=trial_start_s + onsets["mpe"],
            release_s=trial_start_s + onsets["flight"],
            flight_end_s=trial_start_s + onsets["decide"],
            decision_s=trial_start_s + timeline.duration_s,
        )
