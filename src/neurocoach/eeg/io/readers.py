"""Single-file readers: everything MNE reads, and XDF through pyxdf.

:func:`read_raw` dispatches on the file's extension (:data:`MNE_EXTENSIONS` to
:func:`mne.io.read_raw`, ``.xdf`` to :func:`read_xdf`) and turns every failure into
an :class:`~neurocoach._validate.InputError` that names the file.
"""

from __future__ import annotations

import logging
import warnings
from pathlib import Path

import mne
import numpy as np

from neurocoach._validate import InputError

__all__ = ["MNE_EXTENSIONS", "read_raw", "read_xdf", "check_raw"]

logger = logging.getLogger(__name__)

#: What MNE's EDF/BDF/GDF reader warns when the header's record count exceeds the file.
_TRUNCATED = "does not match the file size"

MNE_EXTENSIONS: tuple[str, ...] = (".edf", ".bdf", ".gdf", ".vhdr", ".set", ".fif",
                                   ".fif.gz", ".cnt", ".mff")
"""Extensions read through :func:`mne.io.read_raw` (EDF, BDF, GDF, BrainVision header,
EEGLAB, FIF, Neuroscan CNT, EGI MFF)."""

_UNIT_SCALE = {"v": 1.0, "volts": 1.0, "mv": 1e-3, "millivolts": 1e-3, "uv": 1e-6,
               "µv": 1e-6, "microvolts": 1e-6, "nv": 1e-9}


def _ext(path: Path) -> str:
    name = path.name.lower()
    return ".fif.gz" if name.endswith(".fif.gz") else path.suffix.lower()


def check_raw(raw: mne.io.BaseRaw, source: str) -> mne.io.BaseRaw:
    """Refuse a recording with non-finite samples or flat EEG channels.

    Raises
    ------
    InputError
        Naming ``source`` and the first bad channel.
    """
    picks = mne.pick_types(raw.info, eeg=True, eog=True, exclude=[])
    if picks.size == 0:
        raise InputError(f"{source}: no EEG channel found; check the channel types.")
    data = raw.get_data(picks=picks)
    bad = ~np.isfinite(data)
    if bad.any():
        ch, t = np.argwhere(bad)[0]
        raise InputError(
            f"{source}: channel {raw.ch_names[picks[ch]]} has a NaN or infinite sample at "
            f"{t / raw.info['sfreq']:.3f} s; interpolate or drop the channel first.")
    flat = np.ptp(data, axis=1) == 0
    if flat.any():
        name = raw.ch_names[picks[int(np.flatnonzero(flat)[0])]]
        raise InputError(
            f"{source}: channel {name} is flat (constant); mark it bad "
            "(raw.info['bads']) and interpolate or drop it.")
    return raw


def read_raw(path: str | Path, *, check: bool = True) -> mne.io.BaseRaw:
    """Read one recording (preloaded).

    Parameters
    ----------
    path : str or Path
        A file with one of :data:`MNE_EXTENSIONS` or ``.xdf``.
    check : bool
        Run :func:`check_raw` (no NaN, no flat channel).

    Returns
    -------
    mne.io.BaseRaw
        Data in volts, annotations as stored in the file.
    """
    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such file; give the path of a recording.")
    ext = _ext(path)
    if ext == ".xdf":
        raw = read_xdf(path)
    elif ext in MNE_EXTENSIONS:
        try:
            with warnings.catch_warnings(record=True) as caught:  # kept off the terminal
                warnings.simplefilter("always")
                raw = mne.io.read_raw(path, preload=True, verbose="warning")
        except Exception as err:  # MNE raises many types for damaged files
            raise InputError(
                f"{path}: cannot be read as {ext} ({type(err).__name__}: "
                f"{str(err).splitlines()[0] if str(err) else 'no message'}); the file may be "
                "truncated or damaged: copy it again from the source.") from None
        for warning in caught:
            logger.debug("%s: %s", path, warning.message)
            if _TRUNCATED in str(warning.message):
                raise InputError(
                    f"{path}: its header promises more data than the file holds (cut short "
                    f"after {raw.n_times} samples); copy it again from the source, or repair "
                    "the header if the recording was stopped early.")
    else:
        raise InputError(
            f"{path}: unknown extension {ext!r}; readable are "
            f"{', '.join(MNE_EXTENSIONS + ('.xdf',))}.")
    return check_raw(raw, str(path)) if check else raw


def _xdf_channel_info(stream: dict) -> tuple[list[str], list[float]]:
    info = stream["info"]
    n = int(info["channel_count"][0])
    names = [f"EEG{i + 1:03d}" for i in range(n)]
    scale = [1e-6] * n  # LSL EEG streams conventionally carry microvolts
    try:
        chans = info["desc"][0]["channels"][0]["channel"]
        for i, ch in enumerate(chans[:n]):
            if ch.get("label"):
                names[i] = str(ch["label"][0])
            unit = str(ch.get("unit", [""])[0] or "").strip().lower()
            if unit in _UNIT_SCALE:
                scale[i] = _UNIT_SCALE[unit]
    except (KeyError, IndexError, TypeError):
        logger.info("XDF stream %s has no channel descriptions; naming channels EEG001..",
                    info.get("name", ["?"])[0])
    return names, scale


def read_xdf(path: str | Path, eeg_stream: str | None = None,
             marker_stream: str | None = None) -> mne.io.RawArray:
    """Read an XDF file (Lab Streaming Layer recording) with pyxdf.

    Parameters
    ----------
    path : str or Path
        The ``.xdf`` file.
    eeg_stream : str, optional
        Name of the EEG stream; default: the first stream of type ``EEG`` with a
        nominal rate.
    marker_stream : str, optional
        Name of the marker stream; default: every irregular string stream (type
        ``Markers``). Each marker becomes a zero-length annotation at its time stamp
        relative to the first EEG sample (pyxdf synchronises the clocks).

    Returns
    -------
    mne.io.RawArray
        EEG in volts (channel units from the stream description, microvolts when
        absent), one annotation per marker.
    """
    import pyxdf

    path = Path(path)
    try:
        streams, _ = pyxdf.load_xdf(str(path))
    except Exception as err:
        raise InputError(
            f"{path}: cannot be read as XDF ({type(err).__name__}); the file may be "
            "truncated or damaged.") from None

    def name(s: dict) -> str:
        return str(s["info"]["name"][0])

    def kind(s: dict) -> str:
        return str(s["info"]["type"][0]).lower()

    regular = [s for s in streams if float(s["info"]["nominal_srate"][0]) > 0]
    if eeg_stream is not None:
        eeg = [s for s in regular if name(s) == eeg_stream]
    else:
        eeg = [s for s in regular if kind(s) == "eeg"] or regular
    if not eeg:
        raise InputError(
            f"{path}: no EEG stream{' named ' + repr(eeg_stream) if eeg_stream else ''}; "
            f"streams present: {[name(s) for s in streams]}.")
    eeg = eeg[0]
    ts = np.asarray(eeg["time_stamps"], dtype=float)
    data = np.asarray(eeg["time_series"], dtype=float)
    if ts.size < 2:
        raise InputError(f"{path}: EEG stream {name(eeg)!r} holds fewer than 2 samples.")
    names, scale = _xdf_channel_info(eeg)
    sfreq = float(eeg["info"]["nominal_srate"][0])
    info = mne.create_info(names, sfreq, ch_types="eeg")
    raw = mne.io.RawArray((data * np.asarray(scale)[None, :]).T, info, verbose="error")
    markers = [s for s in streams if s is not eeg and float(s["info"]["nominal_srate"][0]) == 0
               and (marker_stream is None and kind(s) == "markers"
                    or marker_stream is not None and name(s) == marker_stream)]
    if marker_stream is not None and not markers:
        raise InputError(f"{path}: no marker stream named {marker_stream!r}.")
    onsets, desc = [], []
    t_end = ts[0] + data.shape[0] / sfreq
    for m in markers:
        for t, value in zip(m["time_stamps"], m["time_series"], strict=True):
            label = str(value[0]) if len(value) else ""
            if not ts[0] <= t < t_end:
                raise InputError(
                    f"{path}: marker {label!r} at {t:.3f} s lies outside the EEG recording "
                    f"({ts[0]:.3f}-{t_end:.3f} s); check the clocks or cut the marker.")
            onsets.append(t - ts[0])
            desc.append(label)
    raw.set_annotations(mne.Annotations(onsets, np.zeros(len(onsets)), desc))
    return raw
