"""What both live paradigms share: the source's time base, trial records, latency figures.

The time base, :class:`StreamClock` (and :func:`timing_description`, which declares it),
lives in :mod:`neurocoach.bci.live.clock`, where a recording's loader reads it too; it
is imported here for the paradigms.
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable, Iterable
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import sklearn

from neurocoach.bci.live.clock import StreamClock, timing_description
from neurocoach.store.run_dir import remove_partial_writes

__all__ = ["StreamClock", "TrialRecord", "confirm_fit", "discard_unconfirmed", "fast_checks",
           "fit_in_thread", "latency_summary", "save_fitted", "timing_description",
           "wait_for_fit"]

logger = logging.getLogger(__name__)


@dataclass
class TrialRecord:
    """One trial as ``live.json`` holds it (and the store, and the decision stream).

    Attributes
    ----------
    trial : int
        Running index over the session, calibration first.
    phase : {"calibration", "online"}
    decision : str or None
        What the loop decided (seed 000: ``"hit"``/``"miss"``/``"unused"``; seed 001:
        the decoded class); None for calibration and excluded trials.
    reward : float or None
        What the learner received (None: not used).
    latency_ms : float or None
        From the local-clock time of the window's last sample to the push of the
        decision.
    deadline_met : bool or None
    excluded : bool
    reason : str or None
        Why an excluded trial was excluded.
    extra : dict
        The paradigm's own fields (state, action, truth, probabilities...).
    """

    trial: int
    phase: str
    decision: str | None = None
    reward: float | None = None
    latency_ms: float | None = None
    deadline_met: bool | None = None
    excluded: bool = False
    reason: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON: the record's fields, ``extra`` merged in."""
        out = asdict(self)
        extra = out.pop("extra")
        return {**out, **extra}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrialRecord:
        """The record :meth:`to_dict` wrote."""
        own = {k: data[k] for k in ("trial", "phase", "decision", "reward", "latency_ms",
                                    "deadline_met", "excluded", "reason") if k in data}
        return cls(**own, extra={k: v for k, v in data.items() if k not in own})


def latency_summary(records: list[TrialRecord]) -> dict[str, float | int | None]:
    """``p50``, ``p99``, ``max`` latency (ms) over decided trials, and their count."""
    values = np.array([r.latency_ms for r in records
                       if r.latency_ms is not None and not r.excluded], float)
    if values.size == 0:
        return {"p50": None, "p99": None, "max": None, "n": 0}
    return {"p50": float(np.percentile(values, 50)), "p99": float(np.percentile(values, 99)),
            "max": float(values.max()), "n": int(values.size)}


@contextmanager
def fast_checks():
    """scikit-learn without its per-call input checks, for a window the loop has checked.

    The buffer refuses NaN and infinite samples before a window reaches a decoder
    (:class:`~neurocoach.bci.live.buffer.SampleBuffer`), so scikit-learn's finiteness
    and parameter checks are skipped (``assume_finite``, ``skip_parameter_validation``):
    the same decision, a millisecond sooner.
    """
    with sklearn.config_context(assume_finite=True, skip_parameter_validation=True):
        yield


def fit_in_thread(work: Callable[[], dict[str, Any]],
                  done: Callable[[dict[str, Any]], None]) -> threading.Thread:
    """Run a calibration fit in a daemon thread, so the loop keeps reading the streams.

    ``done`` receives what ``work`` returns, or ``{"error": "<type>: <message>"}`` if it
    raised: the paradigm reports a failed fit and calibrates on more trials, the session
    goes on.
    """
    def guarded() -> None:
        try:
            result = work()
        except Exception as err:  # noqa: BLE001 (reported by the loop, which goes on)
            result = {"error": f"{type(err).__name__}: {err}"}
        done(result)

    thread = threading.Thread(target=guarded, name="calibration-fit", daemon=True)
    thread.start()
    return thread


def discard_unconfirmed(paths: Iterable[Path]) -> None:
    """Remove detector files that no calibration checkpoint confirms, before a fit.

    The fit's thread writes the detector files (each whole or not at all) and the loop
    then commits the calibration's checkpoint. Files that exist when a fit starts are
    unconfirmed: a fit that failed after writing one of them, or a run stopped between
    the files and the checkpoint (its resume fits again on the same stored trials, with
    the same seeds). The temporary files of a save cut short go too.

    Parameters
    ----------
    paths : iterable of Path
        The detector files a fit is about to write (``<name>.skops``).
    """
    for path in paths:
        remove_partial_writes(path)
        if path.exists():
            logger.warning("%s has no calibration checkpoint: it is fitted again", path.name)
            path.unlink()


def save_fitted(save: Callable[[], None]) -> str | None:
    """Write a fit's detectors (in the fit's thread); an ``OSError`` comes back as text.

    A detector that cannot be written (a full disk, a read-only directory) does not
    stop the session: it goes online with the detectors it holds, commits no
    calibration checkpoint, and a resumed run fits them again from the stored trials.

    Parameters
    ----------
    save : callable
        Writes every detector of the fit.

    Returns
    -------
    str or None
        ``"<type>: <message>"`` of the failure; None when all were written.
    """
    try:
        save()
    except OSError as err:
        return f"{type(err).__name__}: {err}"
    return None


def confirm_fit(engine, fitted: dict[str, Any], checkpoint: str,
                arrays: dict[str, np.ndarray], what: str, held: str) -> None:
    """Commit a fit's calibration checkpoint, or tell why none confirms its files.

    The checkpoint is what a resume trusts (:func:`discard_unconfirmed`), so it is
    written only when :func:`save_fitted` wrote every detector; otherwise the fault says
    so and the session goes online with the detectors in memory.

    Parameters
    ----------
    engine : LiveSession
        The session (its store, run id and fault log).
    fitted : dict
        What the fit returned: ``n`` (trials) and ``unsaved`` (None, or the failure).
    checkpoint : str
        The checkpoint's name in the run store.
    arrays : dict of str to ndarray
        What the checkpoint holds.
    what, held : str
        The fault's words for the detectors, e.g. ``"the decoder"`` and ``"it"``.
    """
    if fitted["unsaved"] is None:
        engine.store.save_checkpoint(engine.run_id, checkpoint, fitted["n"], arrays)
    else:
        engine.fault("calibration", f"{what} could not be saved ({fitted['unsaved']})",
                     f"going online with {held} in memory; a resume fits {held} again "
                     "from the stored trials")


def wait_for_fit(thread: threading.Thread | None, timeout_s: float = 60.0) -> None:
    """Let a session's fit end before the session does (its thread writes files).

    Parameters
    ----------
    thread : threading.Thread or None
        The paradigm's fitting thread, None when it fits nothing.
    timeout_s : float
        Longest wait, s; a fit still running then is reported and left.
    """
    if thread is None:
        return
    thread.join(timeout_s)
    if thread.is_alive():
        logger.warning("the calibration fit still runs after %.0f s; the session ends "
                       "without it", timeout_s)
