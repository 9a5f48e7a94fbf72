"""Simulated datasets as real files, and a reader for directories of recordings.

Layout written by :func:`write_dataset` (``paradigm`` is ``seed000`` or ``seed001``):

* ``bids``: a BIDS dataset made by mne-bids (BrainVision files,
  ``sub-01/ses-01/eeg/sub-01_ses-01_task-seed001_eeg.vhdr`` with ``events.tsv`` whose
  ``trial_type`` is the annotation, e.g. ``error/large/left`` or ``flight/error``).
* ``edf`` / ``brainvision`` / ``fif``: the same BIDS-like names, one file per subject and
  session, written by MNE's exporters (EDF+ through edfio, BrainVision through pybv)
  or :meth:`mne.io.Raw.save`; annotations travel inside the files.

Every layout also gets :data:`DATASET_FILE` at its root (paradigm, format, the files,
the simulator parameters of every session, the random seed, package versions).

:func:`read_dataset` reads such a directory back, and also a plain BIDS dataset, the
native layouts of BNCI 013-2015 and of the Kaggle NER 2015 challenge, or any
directory of files that :func:`~neurocoach.eeg.io.readers.read_raw` reads.
"""

from __future__ import annotations

import dataclasses
import datetime as dt
import json
import logging
import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mne
import numpy as np

from neurocoach._validate import InputError, check_float, check_int, check_option
from neurocoach.eeg.io.public import read_bnci2015_013, read_kaggle_ner2015
from neurocoach.eeg.io.readers import MNE_EXTENSIONS, check_raw, read_raw

__all__ = ["DATASET_FILE", "FORMATS", "MEMORY_FRACTION", "PARADIGMS", "Recording",
           "check_fits_in_memory", "dataset_bytes", "simulate_dataset", "write_dataset",
           "read_dataset"]

logger = logging.getLogger(__name__)

DATASET_FILE = "neurocoach_dataset.json"
"""Name of the description file at the root of a written dataset."""
FORMATS: tuple[str, ...] = ("bids", "edf", "brainvision", "fif")
"""Formats :func:`write_dataset` writes."""
PARADIGMS: tuple[str, ...] = ("seed000", "seed001")
"""Simulated paradigms."""
_SUFFIX = {"edf": ".edf", "brainvision": ".vhdr", "fif": ".fif"}


@dataclass
class Recording:
    """One recording session of one subject.

    Attributes
    ----------
    subject, session : str
        Labels such as ``'01'``.
    raw : mne.io.BaseRaw
        The data (volts) with annotations.
    paradigm : str or None
        ``'seed000'``, ``'seed001'``, or None for another source (real data).
    params : object or None
        The simulator parameters when simulated here.
    """

    subject: str
    session: str
    raw: mne.io.BaseRaw
    paradigm: str | None = None
    params: object | None = None


def _meas_date(subject: int, session: int) -> dt.datetime:
    return dt.datetime(2020, 1, 1, tzinfo=dt.timezone.utc) + dt.timedelta(
        days=100 * subject + session)


#: How much of the machine's memory a simulated dataset may take (its recordings are held
#: in memory until written, and writing copies them once more).
MEMORY_FRACTION = 0.5
_COPIES = 3  # the recordings, the writer's copy, and the simulator's working arrays


def dataset_bytes(paradigm: str, n_subjects: int, n_sessions: int,
                  trials_per_session: int, runs_per_session: int) -> int:
    """The bytes of EEG (float64) that :func:`simulate_dataset` would hold in memory."""
    from neurocoach.eeg.simulate import DEFAULT_PARAMS, SEED000_CHANNELS, n_times
    from neurocoach.eeg.simulate_seed001 import SEED001_DEFAULT

    if paradigm == "seed000":
        per_session = trials_per_session * n_times(DEFAULT_PARAMS) * len(SEED000_CHANNELS)
    else:
        p = SEED001_DEFAULT
        per_session = (runs_per_session * int(round(p.run_s * p.sfreq_hz))
                       * len(p.channels))
    return 8 * n_subjects * n_sessions * per_session


def _memory_bytes() -> int:
    """The machine's memory, or the container's limit where that is lower (cgroup v2)."""
    physical = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    try:
        limit = Path("/sys/fs/cgroup/memory.max").read_text().strip()
    except OSError:
        return physical
    return min(physical, int(limit)) if limit.isdigit() else physical


def check_fits_in_memory(paradigm: str, n_subjects: int, n_sessions: int,
                         trials_per_session: int, runs_per_session: int) -> None:
    """Refuse a dataset that :func:`simulate_dataset` could not hold in this machine's
    memory (:data:`MEMORY_FRACTION` of it), before any of it is made."""
    need = _COPIES * dataset_bytes(paradigm, n_subjects, n_sessions, trials_per_session,
                                   runs_per_session)
    limit = MEMORY_FRACTION * _memory_bytes()
    if need > limit:
        count, option = ((trials_per_session, "trials") if paradigm == "seed000"
                         else (runs_per_session, "runs"))
        raise InputError(
            f"{n_subjects} subjects x {n_sessions} sessions x {count} {option} of {paradigm} "
            f"would need about {need / 2**30:,.1f} GiB of memory; this machine allows "
            f"{limit / 2**30:,.1f} GiB (half of its memory): give fewer --subjects, "
            f"--sessions or --{option}, or make several datasets with different --seed.")


def simulate_dataset(
    paradigm: str, n_subjects: int, rng_seed: int = 0, *, n_sessions: int = 2,
    trials_per_session: int = 50, runs_per_session: int = 2, snr: float = 1.0,
    advance: Callable[[int], None] | None = None,
) -> list[Recording]:
    """Simulate subjects and sessions of a paradigm.

    Parameters
    ----------
    paradigm : {'seed000', 'seed001'}
        Seed 000's ball throw (7 channels at 200 Hz, ``trials_per_session`` throws, a
        perceived failure with the subject's error rate ``N(0.58, 0.06)``) or seed
        001's five baskets (32 channels at 256 Hz, ``runs_per_session`` runs of 50
        movements).
    n_subjects, n_sessions : int
        Counts; subjects and sessions are drawn around the default person.
    rng_seed : int
        Seed of :class:`numpy.random.SeedSequence`; each subject gets its own stream,
        so subject 1 is the same whatever ``n_subjects``.
    snr : float
        The simulator's task-signal knob.
    advance : callable, optional
        Progress: ``advance(1)`` after each recording (``n_subjects * n_sessions``).

    Returns
    -------
    list of Recording
        Subject-major, sessions in order.
    """
    from neurocoach.eeg.simulate import (
        DEFAULT_PARAMS,
        draw_subject,
        simulate_trials,
        trials_to_raw,
    )
    from neurocoach.eeg.simulate_seed001 import (
        SEED001_DEFAULT,
        draw_session,
        draw_subject_seed001,
        simulate_seed001,
    )

    check_option("paradigm", paradigm, PARADIGMS)
    n_subjects = check_int("n_subjects", n_subjects, min_value=1, max_value=1000)
    n_sessions = check_int("n_sessions", n_sessions, min_value=1, max_value=100)
    trials_per_session = check_int("trials_per_session", trials_per_session, min_value=2)
    runs_per_session = check_int("runs_per_session", runs_per_session, min_value=1)
    snr = check_float("snr", snr, min_value=0.0, min_inclusive=False)
    rng_seed = check_int("rng_seed", rng_seed, min_value=0)
    check_fits_in_memory(paradigm, n_subjects, n_sessions, trials_per_session,
                          runs_per_session)
    out = []
    for s, seq in enumerate(np.random.SeedSequence(rng_seed).spawn(n_subjects), start=1):
        rng = np.random.default_rng(seq)
        if paradigm == "seed000":
            person = draw_subject(rng, dataclasses.replace(DEFAULT_PARAMS, snr=snr))
            error_rate = float(np.clip(rng.normal(0.58, 0.06), 0.3, 0.85))
        else:
            person = draw_subject_seed001(rng, dataclasses.replace(SEED001_DEFAULT, snr=snr))
        for k in range(1, n_sessions + 1):
            params = draw_session(rng, person)
            if paradigm == "seed000":
                errp = rng.random(trials_per_session) < error_rate
                erd = np.ones(trials_per_session, bool)
                raw = trials_to_raw(simulate_trials(erd, errp, rng, params), errp, erd,
                                    params)
                raw.info["line_freq"] = 50.0
            else:
                raw = simulate_seed001(rng, params, runs_per_session)
            raw.set_meas_date(_meas_date(s, k))
            out.append(Recording(f"{s:02d}", f"{k:02d}", raw, paradigm, params))
            if advance is not None:
                advance(1)
    return out


def _jsonable(value: object) -> object:
    if dataclasses.is_dataclass(value):
        return {k: _jsonable(v) for k, v in dataclasses.asdict(value).items()}
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def write_dataset(recordings: list[Recording], out: str | Path, fmt: str, *,
                  rng_seed: int | None = None,
                  advance: Callable[[int], None] | None = None) -> list[Path]:
    """Write recordings as files; refuses to overwrite anything.

    Parameters
    ----------
    recordings : list of Recording
        E.g. from :func:`simulate_dataset`; all of one paradigm.
    out : str or Path
        An existing empty directory (see
        :func:`neurocoach.store.run_dir.new_run_dir`).
    fmt : {'bids', 'edf', 'brainvision', 'fif'}
        File format.
    rng_seed : int, optional
        Recorded in :data:`DATASET_FILE`.
    advance : callable, optional
        Progress: ``advance(1)`` after each recording's file.

    Returns
    -------
    list of Path
        The recording files written (BrainVision: the ``.vhdr`` headers).
    """
    from neurocoach.store.run_dir import versions, write_json_exclusive

    check_option("format", fmt, FORMATS)
    out = Path(out)
    if not out.is_dir():
        raise InputError(f"{out}: not a directory; create it empty first.")
    if any(out.iterdir()):
        raise InputError(f"{out} already holds files; write a dataset into a new or empty "
                         "directory (nothing is ever overwritten).")
    if not recordings:
        raise InputError("no recordings to write.")
    paradigms = {r.paradigm for r in recordings}
    if len(paradigms) != 1:
        raise InputError(f"recordings mix paradigms {sorted(map(str, paradigms))}.")
    paradigm = recordings[0].paradigm or "eeg"
    task = re.sub(r"[^A-Za-z0-9]", "", paradigm)
    written = []
    advance = advance or (lambda k: None)
    for rec in recordings:
        if fmt == "bids":
            import mne_bids

            bids_path = mne_bids.BIDSPath(subject=rec.subject, session=rec.session,
                                          task=task, datatype="eeg", root=out)
            mne_bids.write_raw_bids(rec.raw, bids_path, format="BrainVision",
                                    allow_preload=True, overwrite=False, verbose=False)
            written.append(bids_path.copy().update(suffix="eeg", extension=".vhdr").fpath)
            advance(1)
            continue
        folder = out / f"sub-{rec.subject}" / f"ses-{rec.session}" / "eeg"
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / f"sub-{rec.subject}_ses-{rec.session}_task-{task}_eeg{_SUFFIX[fmt]}"
        if path.exists():
            raise InputError(f"{path} already exists; it is never overwritten.")
        if fmt == "fif":
            rec.raw.save(path, overwrite=False, verbose="error")
        else:
            rec.raw.export(path, fmt=fmt, overwrite=False, verbose="error")
        written.append(path)
        advance(1)
    if fmt == "bids":
        (out / ".bidsignore").write_text(DATASET_FILE + "\n")
    description = {
        "paradigm": paradigm,
        "format": fmt,
        "n_subjects": len({r.subject for r in recordings}),
        "rng_seed": rng_seed,
        "files": [{"subject": r.subject, "session": r.session, "n_times": int(r.raw.n_times),
                   "path": str(p.relative_to(out))} for r, p in zip(recordings, written,
                                                                    strict=True)],
        "simulator": [_jsonable(r.params) for r in recordings],
        "versions": versions() | _io_versions(),
    }
    write_json_exclusive(out / DATASET_FILE, description)
    logger.info("wrote %d %s recordings to %s", len(written), fmt, out)
    return written


def _io_versions() -> dict[str, str]:
    from importlib import metadata

    out = {}
    for name in ("mne-bids", "edfio", "pybv", "pyxdf"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


_SUB = re.compile(r"sub-([A-Za-z0-9]+)")
_SES = re.compile(r"ses-([A-Za-z0-9]+)")


def _labels_from_name(path: Path) -> tuple[str, str]:
    s, k = _SUB.search(str(path)), _SES.search(str(path))
    return (s.group(1) if s else path.stem), (k.group(1) if k else "01")


def _normalise_annotations(raw: mne.io.BaseRaw) -> mne.io.BaseRaw:
    """Undo the prefixes BrainVision readers add (``'Comment/flight/error'``)."""
    desc = [re.sub(r"^(Comment|Stimulus|Response)/", "", d) for d in raw.annotations.description]
    if list(desc) != list(raw.annotations.description):
        ann = raw.annotations
        raw.set_annotations(mne.Annotations(ann.onset, ann.duration, desc, ann.orig_time))
    return raw


def _check_description(desc: object, desc_file: Path) -> list[dict]:
    """The description's ``files``, each checked; one line naming the first fault.

    A description from elsewhere may name files outside its directory (an absolute
    path, ``..``): refused, like a missing key or a value of the wrong type.
    """
    damaged = f"{desc_file}: the dataset description is damaged"
    if not isinstance(desc, dict):
        raise InputError(f"{damaged}: a JSON object was expected, got a "
                         f"{type(desc).__name__}; write it again with 'neurocoach data "
                         "simulate'.")
    files = desc.get("files")
    if not isinstance(files, list):
        raise InputError(f"{damaged}: 'files' must be a list of recordings, got "
                         f"{type(files).__name__}.")
    if desc.get("format") == "bids":
        return files
    for k, f in enumerate(files):
        where = f"{damaged}: files[{k}]"
        if not isinstance(f, dict):
            raise InputError(f"{where} must be an object with path, subject and session.")
        for key in ("path", "subject", "session"):
            if not isinstance(f.get(key), (str, int)) or isinstance(f.get(key), bool):
                raise InputError(f"{where} has no valid {key!r} (got {f.get(key)!r}).")
        rel = Path(str(f["path"]))
        if rel.is_absolute() or ".." in rel.parts:
            raise InputError(f"{where}: path {str(rel)!r} leaves the dataset's directory; "
                             "a description may name only files inside it.")
        if f.get("n_times") is not None:
            check_int(f"{where}: n_times", f["n_times"], min_value=1)
    return files


def read_dataset(path: str | Path) -> tuple[str | None, list[Recording]]:
    """Read a directory of recordings.

    Recognised, in this order: a directory written by :func:`write_dataset`
    (:data:`DATASET_FILE`); a BIDS dataset (``dataset_description.json``; read with
    mne-bids, ``trial_type`` becoming the annotations); BNCI 013-2015
    (``Subject*_s*.mat``); the Kaggle NER 2015 CSVs (``Data_S*_Sess*.csv``, labels from
    ``TrainLabels.csv`` beside them); else every file with an extension of
    :data:`~neurocoach.eeg.io.readers.MNE_EXTENSIONS` or ``.xdf``.

    Returns
    -------
    paradigm : str or None
        From :data:`DATASET_FILE` or the BIDS task (``seed000``/``seed001``), else None.
    recordings : list of Recording
        Sorted by subject and session.
    """
    root = Path(path)
    if not root.is_dir():
        raise InputError(f"--data {root}: not a directory of recordings.")
    desc_file = root / DATASET_FILE
    if desc_file.exists():
        try:
            desc = json.loads(desc_file.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise InputError(f"{desc_file}: unreadable ({type(err).__name__}); the "
                             "dataset description is damaged.") from None
        files = _check_description(desc, desc_file)
        if desc.get("format") == "bids":
            return _read_bids(root)
        recs = []
        for f in files:
            raw = _normalise_annotations(read_raw(root / f["path"]))
            n = int(f.get("n_times", raw.n_times))
            if raw.n_times > n:  # EDF pads the last data record (and marks it)
                raw.crop(tmax=(n - 1) / raw.info["sfreq"])
                ann = raw.annotations
                keep = ~((ann.description == "BAD_ACQ_SKIP")
                         & (ann.onset - raw.first_time >= (n - 1) / raw.info["sfreq"]))
                raw.set_annotations(ann[np.flatnonzero(keep)])
            recs.append(Recording(f["subject"], f["session"], raw, desc.get("paradigm")))
        return desc.get("paradigm"), recs
    if (root / "dataset_description.json").exists():
        return _read_bids(root)
    mats = sorted(root.glob("Subject*_s*.mat"))
    if mats:
        recs = []
        for f in mats:
            subject, session = re.search(r"Subject(\d+)_s(\d+)", f.name).groups()
            for k, raw in enumerate(read_bnci2015_013(f)):
                recs.append(Recording(subject, f"{session}", check_raw(raw, f"{f} run {k + 1}")))
        return None, recs
    csvs = sorted(root.glob("Data_S*_Sess*.csv"))
    if csvs:
        recs = []
        for f in csvs:
            subject, session = re.search(r"Data_S(\d+)_Sess(\d+)", f.name).groups()
            recs.append(Recording(subject, session, check_raw(read_kaggle_ner2015(f), str(f))))
        return None, recs
    files = sorted(p for p in root.rglob("*") if p.is_file() and (
        p.suffix.lower() in MNE_EXTENSIONS + (".xdf",) or p.name.lower().endswith(".fif.gz")))
    if not files:
        raise InputError(f"--data {root}: no recording found (looked for {DATASET_FILE}, "
                         "BIDS, Subject*_s*.mat, Data_S*_Sess*.csv and EEG files).")
    recs = []
    for f in files:
        subject, session = _labels_from_name(f)
        recs.append(Recording(subject, session, _normalise_annotations(read_raw(f))))
    return None, recs


def _read_bids(root: Path) -> tuple[str | None, list[Recording]]:
    import mne_bids

    paths = mne_bids.find_matching_paths(root, datatypes="eeg", suffixes="eeg",
                                         extensions=[".vhdr", ".edf", ".bdf", ".set",
                                                     ".fif"])
    if not paths:
        raise InputError(f"{root}: a BIDS dataset without EEG recordings.")
    recs, tasks = [], set()
    for bp in sorted(paths, key=lambda p: str(p.fpath)):
        try:
            raw = mne_bids.read_raw_bids(bp, verbose=False)
        except Exception as err:
            raise InputError(f"{bp.fpath}: cannot be read ({type(err).__name__}); the file "
                             "may be truncated or its sidecars inconsistent.") from None
        raw.load_data()
        tasks.add(bp.task)
        recs.append(Recording(bp.subject or "01", bp.session or "01",
                              check_raw(_normalise_annotations(raw), str(bp.fpath))))
    paradigm = tasks.pop() if len(tasks) == 1 else None
    if paradigm not in PARADIGMS:
        paradigm = None
    for r in recs:
        r.paradigm = paradigm
    return paradigm, recs
