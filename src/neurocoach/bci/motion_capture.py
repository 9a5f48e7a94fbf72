"""Recorded expert throws: junction coordinates per frame, from a CSV or an XDF stream.

Seed 000 measured each throw with a Kinect: the shoulder, elbow and wrist positions per
frame, and the release position and velocity from the last two frames before release
(section II.F). Here a recorded throw comes in as either

* a **CSV** with a header and one row per frame: ``time_s``, then ``shoulder_x``,
  ``shoulder_y``, ``shoulder_z``, ``elbow_x`` ... ``wrist_z`` (metres, world frame:
  x towards the box, z up), an optional ``throw`` column (an id; default one throw per
  file) and a ``release`` column that is 1 on the frame at which the ball leaves the
  hand and 0 elsewhere; or
* an **XDF** file with a motion-capture stream of 9 channels in the same order (type
  ``MoCap``) and a marker stream whose ``release`` markers time each release (read
  through pyxdf, like :func:`neurocoach.eeg.io.read_xdf`).

For each throw the release state is the last two frames at or before the release:
positions from the last, velocities from their difference over their time step — the
seed's estimate, and as noisy as the tracker's frames are. What comes out is the
18-number junction action the SAPM quantises
(:meth:`neurocoach.people.arm.HumanArm.action_vector`'s order) and, through
:func:`neurocoach.robot.imitation.joints_from_junctions` on a chosen arm, the joint
angles and velocities (:class:`~neurocoach.people.throw_parameters.ThrowParameters`)
that the throw library and the robot use. Only the parsing and the two-frame estimate
are written here.
"""

from __future__ import annotations

import csv
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurocoach._validate import InputError
from neurocoach.people.arm import HumanArm
from neurocoach.people.throw_parameters import ThrowParameters

__all__ = ["JUNCTION_COLUMNS", "RecordedThrow", "read_throws_csv", "read_throws_xdf",
           "throw_parameters"]

logger = logging.getLogger(__name__)

JUNCTION_COLUMNS: tuple[str, ...] = tuple(
    f"{j}_{c}" for j in ("shoulder", "elbow", "wrist") for c in "xyz")
"""The nine coordinates of a frame, in :meth:`HumanArm.action_vector`'s order."""


@dataclass(frozen=True)
class RecordedThrow:
    """One recorded throw at release.

    Attributes
    ----------
    throw_id : str
    release_time_s : float
        Time of the release frame, on the recording's clock.
    action_vector : ndarray, shape (18,)
        Shoulder, elbow and wrist positions (m), then their velocities (m/s).
    frame_interval_s : float
        Time between the two frames the velocities come from.
    """

    throw_id: str
    release_time_s: float
    action_vector: np.ndarray
    frame_interval_s: float


def _release_state(t: np.ndarray, xyz: np.ndarray, k: int, source: str) -> tuple[np.ndarray,
                                                                                float]:
    if k < 1:
        raise InputError(f"{source}: the release is on the first frame; the velocity needs "
                         "the frame before it.")
    dt = float(t[k] - t[k - 1])
    if not dt > 0:
        raise InputError(f"{source}: frames at {t[k - 1]:.4f} s and {t[k]:.4f} s are not in "
                         "increasing time order.")
    pos, vel = xyz[k], (xyz[k] - xyz[k - 1]) / dt
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
        raise InputError(f"{source}: a junction coordinate at the release is not a number "
                         "(a tracking dropout?); drop that throw.")
    return np.concatenate([pos, vel]), dt


def read_throws_csv(path: str | Path) -> list[RecordedThrow]:
    """Read the throws of a junction-coordinate CSV (see the module docstring).

    Returns
    -------
    list of RecordedThrow
        In the order of their release frames.
    """
    path = Path(path)
    try:
        with open(path, newline="") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as err:
        raise InputError(f"{path}: cannot be read ({err.strerror}).") from None
    need = ("time_s",) + JUNCTION_COLUMNS + ("release",)
    if not rows:
        raise InputError(f"{path}: no frames.")
    missing = [c for c in need if c not in rows[0]]
    if missing:
        raise InputError(f"{path}: column {missing[0]!r} is missing; a throw CSV has "
                         f"{', '.join(need)} (and optionally 'throw').")
    try:
        data = np.array([[float(r[c]) for c in need] for r in rows])
    except ValueError:
        bad = next(i for i, r in enumerate(rows)
                   if not all(_is_number(r[c]) for c in need))
        raise InputError(f"{path}: row {bad + 2} holds a value that is not a number.") from None
    ids = np.array([r.get("throw") or "1" for r in rows])
    out = []
    for throw_id in dict.fromkeys(ids):  # in order of appearance
        m = ids == throw_id
        t, xyz, rel = data[m, 0], data[m, 1:10], data[m, 10]
        releases = np.flatnonzero(rel == 1)
        if releases.size != 1:
            raise InputError(f"{path}: throw {throw_id} has {releases.size} release frames; "
                             "mark exactly one with release = 1.")
        vector, dt = _release_state(t, xyz, int(releases[0]), f"{path} throw {throw_id}")
        out.append(RecordedThrow(str(throw_id), float(t[releases[0]]), vector, dt))
    return sorted(out, key=lambda r: r.release_time_s)


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_throws_xdf(path: str | Path, mocap_stream: str | None = None,
                    marker: str = "release") -> list[RecordedThrow]:
    """Read the throws of an XDF file: a 9-channel motion stream and release markers.

    Parameters
    ----------
    path : str or Path
    mocap_stream : str, optional
        Name of the motion stream (default: the only stream of type ``MoCap``).
    marker : str
        The marker string that times a release.
    """
    import pyxdf

    path = Path(path)
    try:
        streams, _ = pyxdf.load_xdf(str(path))
    except Exception as err:  # pyxdf raises many types on damaged files
        raise InputError(f"{path}: cannot be read as XDF ({type(err).__name__}); it may be "
                         "truncated.") from None

    def kind(s: dict) -> str:
        return (s["info"].get("type") or [""])[0]

    def name(s: dict) -> str:
        return (s["info"].get("name") or [""])[0]

    motion = [s for s in streams if (name(s) == mocap_stream if mocap_stream
                                     else kind(s).lower() == "mocap")]
    if len(motion) != 1:
        raise InputError(f"{path}: {len(motion)} motion streams match "
                         f"{mocap_stream or 'type MoCap'}; name one with mocap_stream=.")
    markers = [s for s in streams if kind(s).lower() == "markers"]
    if not markers:
        raise InputError(f"{path}: no marker stream; releases are timed by "
                         f"{marker!r} markers.")
    xyz = np.asarray(motion[0]["time_series"], dtype=float)
    t = np.asarray(motion[0]["time_stamps"], dtype=float)
    if xyz.ndim != 2 or xyz.shape[1] != 9:
        raise InputError(f"{path}: the motion stream has shape {xyz.shape}; it needs 9 "
                         f"channels, {', '.join(JUNCTION_COLUMNS)}.")
    out = []
    times = [float(ts) for s in markers for v, ts in zip(s["time_series"], s["time_stamps"],
                                                         strict=True) if v[0] == marker]
    for i, release in enumerate(sorted(times)):
        k = int(np.searchsorted(t, release, side="right")) - 1  # last frame at or before
        vector, dt = _release_state(t, xyz, k, f"{path} release {i + 1}")
        out.append(RecordedThrow(str(i + 1), float(t[k]), vector, dt))
    if not out:
        raise InputError(f"{path}: no {marker!r} marker.")
    return out


def throw_parameters(throws: list[RecordedThrow], arm: HumanArm | None = None,
                     q_start: np.ndarray | None = None) -> list[ThrowParameters]:
    """Joint angles and velocities of recorded throws on an arm, and their ball release.

    Parameters
    ----------
    throws : list of RecordedThrow
        n throws.
    arm : HumanArm, optional
        The arm that performs them (default: the 1.75 m default person).
    q_start : ndarray, shape (5,) or (n, 5), optional
        Initial posture for the fit (default: the middle of each joint's range).

    Notes
    -----
    The wrist flexion (joint 5) moves only the palm, which the three junctions do not
    see, so the fit cannot measure it: it keeps its ``q_start`` value and its velocity
    comes out as the least-squares choice. The ball's release (the palm) is off by the
    hand's length times that angle's error: about 8 mm for 5 degrees. This is a limit
    of the seed's three-junction measurement, not of the fit.

    Returns
    -------
    list of ThrowParameters
        Per throw, ``q`` and ``qdot`` (5,) from a damped-least-squares fit of the
        junction coordinates (:func:`~neurocoach.robot.imitation.joints_from_junctions`),
        and the palm's release position and velocity on that arm, (3,).
    """
    from neurocoach.robot.imitation import joints_from_junctions

    if not throws:
        raise InputError("no throws given.")
    arm = arm or HumanArm()
    vectors = np.stack([t.action_vector for t in throws])
    q0 = (arm.joint_limits_rad().mean(axis=1) if q_start is None
          else np.asarray(q_start, dtype=float))
    q0 = np.broadcast_to(q0, (len(throws), 5)).copy()
    q, qdot = joints_from_junctions(arm, vectors, q0)
    position, velocity = arm.release(q, qdot)
    return [ThrowParameters(q[i], qdot[i], position[i], velocity[i])
            for i in range(len(throws))]
