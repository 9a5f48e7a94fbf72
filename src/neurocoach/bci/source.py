"""Where trials come from: the simulated thrower and brain, behind a source interface.

A *source* yields :class:`TrialRecording` objects, one per throw, each holding the EEG
up to the decision point, the trial's :class:`~neurocoach.bci.protocol.TrialEvents`,
and the measured throw (what a Kinect would give: joint angles, velocities, the 18-number
junction action). A simulated source also knows the truth (did the ball go in, how far
did it land); a live source would leave those None. The teaching loop only reads
recordings, so an LSL source can replace :class:`SimulatedSession` without changing it.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from neurocoach.bci.protocol import TrialEvents
from neurocoach.eeg.simulate import EEGSimulatorParams, simulate_trials
from neurocoach.people.throw_parameters import ThrowParameters
from neurocoach.people.throwers import ExpertThrower, Throw
from neurocoach.world.ring_throw import RingConfiguration, simulate_throws


@dataclass(frozen=True)
class TrialRecording:
    """One throw as the BCI saw it.

    Attributes
    ----------
    eeg_v : ndarray of shape (n_channels, n_samples)
        EEG in volts from the trial's first sample to its decision point.
    sfreq_hz : float
        Sampling rate.
    events : TrialEvents
        The trial's markers, seconds from the first EEG sample.
    throw : ThrowParameters
        The measured throw (world frame).
    action_vector : ndarray of shape (18,)
        Shoulder, elbow and wrist positions (m) and velocities (m/s) at release.
    success : bool or None
        Truth: the ball went through the ring (None when the source cannot know).
    miss_radial_m : float or None
        Truth: horizontal distance of the landing point from the ring centre.
    """

    eeg_v: np.ndarray
    sfreq_hz: float
    events: TrialEvents
    throw: ThrowParameters
    action_vector: np.ndarray
    success: bool | None
    miss_radial_m: float | None


class SimulatedSession:
    """A session of one simulated expert at one box: throws, outcomes and EEG.

    The thrower sees every outcome, and an ErrP follows every failure.

    Parameters
    ----------
    expert : ExpertThrower
        How the person throws.
    brain : EEGSimulatorParams
        What the person's EEG looks like.
    box : RingConfiguration
        The box, one entry per throw of the session.
    rng : numpy.random.Generator
        The session's stream.
    """

    def __init__(self, expert: ExpertThrower, brain: EEGSimulatorParams,
                 box: RingConfiguration, rng: np.random.Generator) -> None:
        self.expert = expert
        self.brain = brain
        self.box = box
        self.rng = rng

    def recordings(self) -> Iterator[TrialRecording]:
        """Yield the session's trials in order (simulated together, as one batch)."""
        throw = self.expert.throw(self.box, self.rng)
        yield from simulated_recordings(throw, self.box, self.brain, self.rng)


def simulated_recordings(throw: Throw, box: RingConfiguration, brain: EEGSimulatorParams,
                         rng: np.random.Generator) -> list[TrialRecording]:
    """Fly ``throw`` (n throws) at ``box`` and record what the thrower's brain emits."""
    outcome = simulate_throws(throw.release_position_m, throw.release_velocity_mps, box)
    eeg = simulate_trials(np.ones(len(throw), bool), ~outcome.success, rng, brain)
    events = TrialEvents.from_params(brain)
    return [
        TrialRecording(
            eeg_v=eeg[t], sfreq_hz=brain.sfreq_hz, events=events,
            throw=ThrowParameters(throw.q[t], throw.qdot[t], throw.release_position_m[t],
                                  throw.release_velocity_mps[t]),
            action_vector=throw.action_vector[t],
            success=bool(outcome.success[t]),
            miss_radial_m=float(outcome.miss_radial_m[t]),
        )
        for t in range(len(throw))
    ]
