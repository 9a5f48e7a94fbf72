"""Saving a trained detector without pickle (skops), with what it needs to be used again.

A detector file (``.skops``, skops' zip format, which rebuilds objects from their
state without executing code from the file) holds the fitted pipeline and a JSON
header: channel names, sampling rate, filter settings, task, class labels, package
versions. :func:`load_detector` only accepts types from ``neurocoach``,
``sklearn``, ``pyriemann``, ``numpy`` and ``scipy``, and checks the header against
the data it will be used on: other channels or another rate fail with a message that
says what the detector needs.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Sequence
from pathlib import Path

from neurocoach._validate import InputError, check_float

__all__ = ["save_detector", "load_detector", "TRUSTED_MODULES"]

logger = logging.getLogger(__name__)

TRUSTED_MODULES: tuple[str, ...] = ("neurocoach", "sklearn", "pyriemann", "numpy", "scipy",
                                    "builtins", "collections")
"""Top-level modules whose types a detector file may contain."""
_FORMAT = "neurocoach-detector/1"


def save_detector(path: str | Path, pipeline, *, channels: Sequence[str], sfreq_hz: float,
                  filters: dict | None = None, task: str = "errp",
                  classes: Sequence | None = None) -> Path:
    """Write a fitted pipeline and its header; refuses to overwrite.

    Parameters
    ----------
    path : str or Path
        Target file (``.skops`` appended when missing).
    pipeline : sklearn estimator
        A fitted pipeline taking epochs ``(n, len(channels), n_times)``.
    channels : sequence of str
        Channel names the pipeline expects, in order.
    sfreq_hz : float
        Sampling rate the pipeline expects, Hz.
    filters : dict, optional
        Filter settings (band, order, type, causal, notch), JSON-serialisable.
    task : str
        What it detects (``'erd'``, ``'errp'``, ``'errp5'``).
    classes : sequence, optional
        Class labels, in the order of the pipeline's outputs.
    """
    import skops.io

    from neurocoach.store.run_dir import versions

    path = Path(path)
    if path.suffix != ".skops":
        path = path.with_name(path.name + ".skops")
    if path.exists():
        raise InputError(f"{path} already exists; it is never overwritten.")
    header = {"format": _FORMAT, "channels": list(channels),
              "sfreq_hz": check_float("sfreq_hz", sfreq_hz, min_value=0.0,
                                      min_inclusive=False),
              "filters": filters or {}, "task": task,
              "classes": [str(c) for c in (classes if classes is not None
                                           else getattr(pipeline, "classes_", []))],
              "versions": versions()}
    skops.io.dump({"header": json.dumps(header), "model": pipeline}, path)
    return path


def load_detector(path: str | Path, *, channels: Sequence[str] | None = None,
                  sfreq_hz: float | None = None) -> tuple[object, dict]:
    """Load a detector written by :func:`save_detector`.

    Parameters
    ----------
    path : str or Path
        The ``.skops`` file.
    channels : sequence of str, optional
        Channels of the data it will see; must equal the stored ones (same order).
    sfreq_hz : float, optional
        Rate of that data; must equal the stored rate.

    Returns
    -------
    pipeline : sklearn estimator
    header : dict
    """
    import skops.io

    path = Path(path)
    if not path.exists():
        raise InputError(f"{path}: no such detector file.")
    try:
        untrusted = skops.io.get_untrusted_types(file=path)
    except Exception as err:
        raise InputError(f"{path}: not a detector file ({type(err).__name__}); it may be "
                         "truncated.") from None
    foreign = [t for t in untrusted if t.split(".")[0] not in TRUSTED_MODULES]
    if foreign:
        raise InputError(f"{path}: holds types outside {TRUSTED_MODULES}: {foreign[:3]}; "
                         "refusing to load it.")
    obj = skops.io.load(path, trusted=untrusted)
    try:
        header = json.loads(obj["header"])
        model = obj["model"]
    except (TypeError, KeyError, json.JSONDecodeError):
        raise InputError(f"{path}: no detector header; was it written by "
                         "save_detector?") from None
    if header.get("format") != _FORMAT:
        raise InputError(f"{path}: unknown detector format {header.get('format')!r}.")
    if channels is not None and list(channels) != header["channels"]:
        missing = [c for c in header["channels"] if c not in channels]
        detail = f"missing {missing}" if missing else "in another order"
        raise InputError(
            f"{path}: the detector was trained on channels {header['channels']}; the data "
            f"has {list(channels)} ({detail}). Pick and order the channels to match.")
    if sfreq_hz is not None and abs(float(sfreq_hz) - header["sfreq_hz"]) > 1e-9:
        raise InputError(
            f"{path}: the detector was trained at {header['sfreq_hz']:g} Hz; the data is at "
            f"{float(sfreq_hz):g} Hz. Resample the data to {header['sfreq_hz']:g} Hz first.")
    return model, header
