"""EEG for seed 000: a simulator of the ball-throw task, pre-processing, features and
the ERD/ERS and ErrP detectors with their cross-validation.

Arrays are epochs ``(n_epochs, n_channels, n_times)`` in volts, channels
:data:`SEED000_CHANNELS` at :data:`SEED000_SFREQ_HZ`.
"""

from neurocoach.eeg.detectors import (
    ERD_CHANNELS,
    ERD_VARIANT,
    ERRP_BAND_VARIANT_HZ,
    ERRP_CHANNELS,
    cross_validate_detector,
    erd_epochs,
    errp_epochs,
    errp_window,
    make_erd_detector,
    make_errp_detector,
    rbf_gamma,
    sensitivity_specificity,
)
from neurocoach.eeg.features import AARFeatures, WaveletEnergy, aar_kalman, wavelet_energy_percent
from neurocoach.eeg.preprocess import (
    ChebyshevBandpass,
    CommonAverageReference,
    PickChannels,
    TimeWindow,
    apply_sos,
    chebyshev_bandpass_sos,
    common_average_reference,
)
from neurocoach.eeg.simulate import (
    SEED000_CHANNELS,
    SEED000_SFREQ_HZ,
    EEGSimulatorParams,
    draw_subject,
    phase_slices,
    raw_to_trials,
    simulate_trials,
    trials_to_raw,
)

__all__ = [
    "SEED000_CHANNELS",
    "SEED000_SFREQ_HZ",
    "EEGSimulatorParams",
    "draw_subject",
    "phase_slices",
    "simulate_trials",
    "trials_to_raw",
    "raw_to_trials",
    "common_average_reference",
    "chebyshev_bandpass_sos",
    "apply_sos",
    "CommonAverageReference",
    "ChebyshevBandpass",
    "PickChannels",
    "TimeWindow",
    "WaveletEnergy",
    "AARFeatures",
    "aar_kalman",
    "wavelet_energy_percent",
    "ERD_CHANNELS",
    "ERRP_CHANNELS",
    "ERRP_BAND_VARIANT_HZ",
    "ERD_VARIANT",
    "rbf_gamma",
    "make_erd_detector",
    "make_errp_detector",
    "erd_epochs",
    "errp_epochs",
    "errp_window",
    "sensitivity_specificity",
    "cross_validate_detector",
]
