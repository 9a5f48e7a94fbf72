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

The durations live in :class:`neurocoach.eeg.simulate.EEGSimulatorParams` (the
simulator emits that timeline); here they become markers. The loop and the decoder are
written against :class:`TrialEvents`, not against the simulator: a live source (a Lab
Streaming Layer marker stream beside the EEG stream) supplies the same events with
times on its own clock.
"""

from __future__ import annotations

from dataclasses import dataclass

from neurocoach.eeg.simulate import EEGSimulatorParams


@dataclass(frozen=True)
class TrialEvents:
    """The markers of one trial, in seconds from the first sample of its EEG.

    ``release_s`` is the end of motor execution, when the ball leaves the hand and the
    system starts waiting 800 ms for an ErrP (seed 000 measures that wait from the
    ERD/ERS onset; in the simulator the throw ends the MPE window).
    """

    fixation_s: float
    mpe_onset_s: float
    release_s: float
    flight_end_s: float
    decision_s: float

    @classmethod
    def from_params(cls, params: EEGSimulatorParams, start_s: float = 0.0) -> TrialEvents:
        """Events of a trial on the simulator's timeline, starting at ``start_s``."""
        mpe = start_s + params.fixation_s
        release = mpe + params.mpe_s
        flight_end = release + params.flight_s
        return cls(start_s, mpe, release, flight_end, flight_end + params.decide_s)

    def sample(self, time_s: float, sfreq_hz: float) -> int:
        """Return the index of the sample at ``time_s``."""
        return int(round(time_s * sfreq_hz))

    def erd_window(self, sfreq_hz: float) -> slice:
        """Samples of motor planning and execution (the ERD/ERS detector's input)."""
        return slice(self.sample(self.mpe_onset_s, sfreq_hz), self.sample(self.release_s, sfreq_hz))

    def errp_input(self, sfreq_hz: float) -> slice:
        """Samples from the trial's start to the end of the 800 ms wait (ErrP input).

        Everything an online system holds when it must decide; the ErrP detector
        filters it causally and keeps the flight window.
        """
        return slice(self.sample(self.fixation_s, sfreq_hz),
                     self.sample(self.flight_end_s, sfreq_hz))
