"""Reading and writing EEG recordings: simulated datasets as real files, everything MNE
reads, XDF (pyxdf), BIDS (mne-bids) and the native layouts of two public ErrP datasets.

Every reader returns :class:`mne.io.Raw` objects whose annotations name the outcome of
each trial (``'error'`` / ``'correct'`` tags), so one pipeline serves all sources.
"""

from neurocoach.eeg.io.dataset import (
    DATASET_FILE,
    FORMATS,
    Recording,
    read_dataset,
    simulate_dataset,
    write_dataset,
)
from neurocoach.eeg.io.public import read_bnci2015_013, read_kaggle_ner2015
from neurocoach.eeg.io.readers import MNE_EXTENSIONS, read_raw, read_xdf

__all__ = [
    "DATASET_FILE",
    "FORMATS",
    "MNE_EXTENSIONS",
    "Recording",
    "read_bnci2015_013",
    "read_dataset",
    "read_kaggle_ner2015",
    "read_raw",
    "read_xdf",
    "simulate_dataset",
    "write_dataset",
]
