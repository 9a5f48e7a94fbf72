"""Native layouts of two public ErrP datasets.

BNCI Horizon 2020 "013-2015 Monitoring error-related potentials" (Chavarriaga &
Millán 2010, EPFL): one MATLAB file per subject and session, ``SubjectNN_sK.mat``,
holding a variable ``run``: an array of run structs, each with ``eeg`` (samples x
channels, microvolts) and ``header`` with ``SampleRate`` (Hz), ``Label`` (channel
names; a trailing extra label, the status channel, is dropped when there is one
more label than columns) and ``EVENT.POS`` (1-based sample) / ``EVENT.TYP``
(event codes). Codes 5 and 10 mark correct movements of the cursor, 6 and 9 erroneous
ones (the coding MOABB uses for this dataset); other codes are kept as
``'bnci/<code>'`` annotations.

Kaggle "BCI Challenge @ NER 2015" (Perrin et al. 2012, P300 speller with feedback):
one CSV per session, ``Data_S02_Sess01.csv``, columns ``Time`` (s), 56 EEG channels
(microvolts), ``EOG``, ``FeedBackEvent`` (1 at each feedback onset, 0 elsewhere),
200 Hz; labels in ``TrainLabels.csv``, columns ``IdFeedBack`` (``S02_Sess01_FB001``)
and ``Prediction``: 1 for a correct ("good") feedback, 0 for an error.

Neither dataset can be downloaded here; the README says where users get them.
"""

from __future__ import annotations

import csv
import logging
import re
from pathlib import Path

import mne
import numpy as np

from neurocoach._validate import InputError

__all__ = ["BNCI_CORRECT_CODES", "BNCI_ERROR_CODES", "read_bnci2015_013",
           "read_kaggle_ner2015", "KAGGLE_SFREQ_HZ"]

logger = logging.getLogger(__name__)

BNCI_CORRECT_CODES: tuple[int, ...] = (5, 10)
"""013-2015 event codes of correct cursor movements."""
BNCI_ERROR_CODES: tuple[int, ...] = (6, 9)
"""013-2015 event codes of erroneous cursor movements."""
KAGGLE_SFREQ_HZ: float = 200.0
"""Sampling rate of the Kaggle challenge CSVs, Hz."""
_KAGGLE_RENAME = {"P08": "PO8"}  # the challenge's CSV header spells PO8 with a zero


def _field(obj: object, name: str, source: str) -> object:
    try:
        return getattr(obj, name)
    except AttributeError:
        raise InputError(f"{source}: field {name!r} is missing; is this a BNCI 013-2015 "
                         "file (SubjectNN_sK.mat)?") from None


def read_bnci2015_013(path: str | Path) -> list[mne.io.RawArray]:
    """Read one ``SubjectNN_sK.mat`` of BNCI 013-2015.

    Returns
    -------
    list of mne.io.RawArray
        One recording per run, EEG in volts, annotations ``'correct'`` / ``'error'``
        at each feedback (plus ``'bnci/<code>'`` for the other codes);
        ``raw.info['subject_info']['his_id']`` holds the subject from the file name.
    """
    import scipy.io

    path = Path(path)
    try:
        mat = scipy.io.loadmat(str(path), struct_as_record=False, squeeze_me=True)
    except Exception as err:
        raise InputError(f"{path}: cannot be read as a MATLAB file ({type(err).__name__}); "
                         "it may be truncated: download it again.") from None
    if "run" not in mat:
        raise InputError(f"{path}: no variable 'run'; is this a BNCI 013-2015 file?")
    runs = np.atleast_1d(mat["run"])
    m = re.search(r"Subject(\d+)_s(\d+)", path.name)
    subject = m.group(1) if m else path.stem
    out = []
    for k, run in enumerate(runs):
        src = f"{path} run {k + 1}"
        eeg = np.atleast_2d(np.asarray(_field(run, "eeg", src), dtype=float))
        header = _field(run, "header", src)
        sfreq = float(_field(header, "SampleRate", src))
        labels = [str(s) for s in np.atleast_1d(_field(header, "Label", src))]
        if len(labels) == eeg.shape[1] + 1:
            labels = labels[:-1]
        if len(labels) != eeg.shape[1]:
            raise InputError(f"{src}: {len(labels)} labels for {eeg.shape[1]} EEG columns.")
        event = _field(header, "EVENT", src)
        pos = np.atleast_1d(np.asarray(_field(event, "POS", src), dtype=int))
        typ = np.atleast_1d(np.asarray(_field(event, "TYP", src), dtype=int))
        if pos.size != typ.size:
            raise InputError(f"{src}: EVENT.POS and EVENT.TYP differ in length.")
        if pos.size and (pos.min() < 1 or pos.max() > eeg.shape[0]):
            bad = int(np.flatnonzero((pos < 1) | (pos > eeg.shape[0]))[0])
            raise InputError(f"{src}: event {bad + 1} at sample {pos[bad]} lies outside the "
                             f"recording (1..{eeg.shape[0]}); the file is inconsistent.")
        info = mne.create_info(labels, sfreq, ch_types="eeg")
        raw = mne.io.RawArray(eeg.T * 1e-6, info, verbose="error")
        desc = ["correct" if t in BNCI_CORRECT_CODES else "error" if t in BNCI_ERROR_CODES
                else f"bnci/{t}" for t in typ]
        raw.set_annotations(mne.Annotations((pos - 1) / sfreq, np.zeros(pos.size), desc))
        raw.info["subject_info"] = {"his_id": f"{subject}"}
        out.append(raw)
    return out


def _read_labels(labels_csv: Path) -> dict[str, int]:
    try:
        with open(labels_csv, newline="") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as err:
        raise InputError(f"{labels_csv}: cannot be read ({err.strerror}).") from None
    if not rows or not {"IdFeedBack", "Prediction"} <= set(rows[0]):
        raise InputError(f"{labels_csv}: needs columns IdFeedBack and Prediction.")
    out = {}
    for i, row in enumerate(rows):
        try:
            out[row["IdFeedBack"]] = int(float(row["Prediction"]))
        except ValueError:
            raise InputError(f"{labels_csv}: row {i + 2} has Prediction "
                             f"{row['Prediction']!r}; expected 0 or 1.") from None
    return out


def read_kaggle_ner2015(path: str | Path, labels_csv: str | Path | None = None
                        ) -> mne.io.RawArray:
    """Read one ``Data_SNN_SessMM.csv`` of the Kaggle BCI Challenge @ NER 2015.

    Parameters
    ----------
    path : str or Path
        The session CSV.
    labels_csv : str or Path, optional
        ``TrainLabels.csv``; default: that file beside ``path`` if present. Without
        labels (the challenge's test set) each feedback is annotated ``'feedback'``.

    Returns
    -------
    mne.io.RawArray
        56 EEG channels and the EOG (type ``eog``) in volts at 200 Hz; one annotation
        per feedback: ``'correct'`` (Prediction 1) or ``'error'`` (Prediction 0).
    """
    path = Path(path)
    m = re.search(r"Data_S(\d+)_Sess(\d+)", path.name)
    if not m:
        raise InputError(f"{path}: name must look like Data_S02_Sess01.csv.")
    subject, session = m.group(1), m.group(2)
    try:
        with open(path, newline="") as handle:
            header = next(csv.reader(handle))
        table = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except (OSError, StopIteration, ValueError) as err:
        raise InputError(f"{path}: cannot be read as the challenge's CSV "
                         f"({type(err).__name__}); the file may be truncated.") from None
    if table.shape[1] != len(header):
        raise InputError(f"{path}: {table.shape[1]} columns of data for {len(header)} "
                         "header names; the file may be truncated.")
    need = ("Time", "EOG", "FeedBackEvent")
    for col in need:
        if col not in header:
            raise InputError(f"{path}: column {col!r} is missing.")
    t = table[:, header.index("Time")]
    if t.size > 1:
        sfreq = float(np.round(1.0 / np.median(np.diff(t)), 6))
    else:
        sfreq = KAGGLE_SFREQ_HZ
    eeg_cols = [c for c in header if c not in need]
    names = [_KAGGLE_RENAME.get(c, c) for c in eeg_cols] + ["EOG"]
    data = table[:, [header.index(c) for c in eeg_cols + ["EOG"]]].T * 1e-6
    info = mne.create_info(names, sfreq, ch_types=["eeg"] * len(eeg_cols) + ["eog"])
    raw = mne.io.RawArray(data, info, verbose="error")
    fb = np.flatnonzero(table[:, header.index("FeedBackEvent")] > 0)
    if labels_csv is None and (path.parent / "TrainLabels.csv").exists():
        labels_csv = path.parent / "TrainLabels.csv"
    labels = _read_labels(Path(labels_csv)) if labels_csv is not None else None
    desc = []
    for k in range(fb.size):
        key = f"S{subject}_Sess{session}_FB{k + 1:03d}"
        if labels is None:
            desc.append("feedback")
        elif key not in labels:
            raise InputError(f"{labels_csv}: no label for feedback {key}; the labels file "
                             "does not belong to this session.")
        else:
            desc.append("correct" if labels[key] == 1 else "error")
    raw.set_annotations(mne.Annotations(fb / sfreq, np.zeros(fb.size), desc))
    raw.info["subject_info"] = {"his_id": subject}
    return raw
