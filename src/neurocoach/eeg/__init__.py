"""EEG for seeds 000 and 001: simulators (the ball throw, 7 channels at 200 Hz; the five
baskets, 32 channels at 256 Hz), readers and writers (:mod:`neurocoach.eeg.io`),
pre-processing, features, the seeds' decoders, leak-free evaluation and persistence.

Arrays are epochs ``(n_epochs, n_channels, n_times)`` in volts unless stated.
"""

from neurocoach.eeg.artifacts import (
    OcularICA,
    RejectionReport,
    reject_by_amplitude,
    remove_ocular_raw,
)
from neurocoach.eeg.channel_selection import AnovaChannelSelector
from neurocoach.eeg.decoders import (
    CLASSIFIERS,
    SVM_GRID,
    CascadeForwardNet,
    FunctionalTree,
    make_classifier,
    make_xdawn_ts_lr,
    svm_from_grid,
)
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
from neurocoach.eeg.erp_features import (
    Flatten,
    TimeWindowSamples,
    make_xdawn_tangent_space,
)
from neurocoach.eeg.evaluation import CVResult, cross_validate, permutation_test
from neurocoach.eeg.features import (
    AAR,
    AARFeatures,
    BinMeans,
    WaveletEnergy,
    aar_kalman,
    wavelet_energy_percent,
)
from neurocoach.eeg.filters import (
    SEED001_BAND_HZ,
    Bandpass,
    Notch,
    Resample,
    bandpass_raw,
    notch_raw,
    resample_raw,
)
from neurocoach.eeg.montages import (
    SEED001_BIPOLAR_PAIRS,
    SEED001_CHANNELS,
    SEED001_FRONTAL_EOG_PROXIES,
    SEED001_SFREQ_HZ,
    BipolarMontage,
    bipolar_raw,
)
from neurocoach.eeg.persistence import load_detector, save_detector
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
from neurocoach.eeg.simulate_seed001 import (
    SEED001_CLASS_NAMES,
    SEED001_CLASSES,
    SEED001_DEFAULT,
    SEED001_EVENT_LABELS,
    Seed001Params,
    draw_session,
    draw_subject_seed001,
    seed001_epochs,
    simulate_seed001,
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
    # seed 001 simulator and montage
    "SEED001_CHANNELS", "SEED001_SFREQ_HZ", "SEED001_BIPOLAR_PAIRS",
    "SEED001_FRONTAL_EOG_PROXIES", "SEED001_CLASSES", "SEED001_CLASS_NAMES",
    "SEED001_EVENT_LABELS", "SEED001_DEFAULT", "Seed001Params", "draw_subject_seed001",
    "draw_session", "simulate_seed001", "seed001_epochs", "BipolarMontage", "bipolar_raw",
    # filters and artifacts
    "SEED001_BAND_HZ", "Bandpass", "Notch", "Resample", "notch_raw", "bandpass_raw",
    "resample_raw", "OcularICA", "remove_ocular_raw", "RejectionReport",
    "reject_by_amplitude",
    # features
    "AAR", "BinMeans", "TimeWindowSamples", "AnovaChannelSelector", "Flatten",
    "make_xdawn_tangent_space",
    # decoders, evaluation, persistence
    "CLASSIFIERS", "SVM_GRID", "FunctionalTree", "CascadeForwardNet", "make_classifier",
    "make_xdawn_ts_lr", "svm_from_grid", "CVResult", "cross_validate", "permutation_test",
    "save_detector", "load_detector",
]
