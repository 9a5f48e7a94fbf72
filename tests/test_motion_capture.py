"""Recorded expert throws (seed 000, II.F): junction coordinates per frame from a CSV or
an XDF motion stream, the release state from the last two frames before release, and
the joint motion on an arm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.bci.motion_capture import (
    JUNCTION_COLUMNS,
    read_throws_csv,
    read_throws_xdf,
    throw_parameters,
)
from neurocoach.people.arm import HumanArm
from neurocoach.people.throwers import ExpertThrower
from neurocoach.world.ring_throw import draw_configurations
from xdf_files import marker_stream, numeric_stream, write_xdf

FPS = 120.0  # a motion-capture rate; a Kinect's 30 Hz doubles the velocity error


@pytest.fixture(scope="module")
def swings():
    """Two throws of an expert as joint trajectories: 0.3 s of frames up to release,
    each joint moving at its release velocity (so the last-two-frame estimate is the
    finite difference of a smooth motion)."""
    rng = np.random.default_rng(0)
    expert = ExpertThrower()
    box = draw_configurations(np.array([3, 20]), rng)
    throw = expert.intended_throw(box, np.radians([45.0, 50.0]))
    t = np.arange(-0.3, 1e-9, 1.0 / FPS)
    return expert.arm, throw, t


def _frames(arm: HumanArm, q_release: np.ndarray, qdot: np.ndarray, t: np.ndarray):
    q = q_release[None] + t[:, None] * qdot[None]
    return arm.junction_positions_m(q)[:, :3].reshape(-1, 9)


def _write_csv(path: Path, arm, throw, t, t0=(10.0, 20.0)):
    lines = [",".join(("time_s",) + JUNCTION_COLUMNS + ("throw", "release"))]
    for i in range(len(throw)):
        xyz = _frames(arm, throw.q[i], throw.qdot[i], t)
        for k, row in enumerate(xyz):
            release = int(k == len(t) - 1)
            lines.append(",".join([f"{t0[i] + t[k]:.6f}"] + [f"{v:.9f}" for v in row]
                                  + [f"t{i}", str(release)]))
    path.write_text("\n".join(lines) + "\n")


def test_csv_release_state_is_the_last_two_frames(tmp_path, swings):
    arm, throw, t = swings
    _write_csv(tmp_path / "throws.csv", arm, throw, t)
    got = read_throws_csv(tmp_path / "throws.csv")
    assert [g.throw_id for g in got] == ["t0", "t1"]
    truth = arm.action_vector(throw.q, throw.qdot)
    for i, g in enumerate(got):
        assert g.release_time_s == pytest.approx([10.0, 20.0][i], abs=1e-6)
        assert g.frame_interval_s == pytest.approx(1.0 / FPS, rel=1e-3)
        np.testing.assert_allclose(g.action_vector[:9], truth[i, :9], atol=1e-8)
        # backward difference of a smooth motion: first-order error in the frame step
        speed = np.linalg.norm(truth[i, 9:].reshape(3, 3), axis=1)
        err = np.linalg.norm((g.action_vector[9:] - truth[i, 9:]).reshape(3, 3), axis=1)
        assert np.all(err <= 0.05 * speed + 1e-3)


def test_joint_motion_and_ball_release_on_the_arm(tmp_path, swings):
    # started from the true wrist angle, which three junctions cannot measure (see
    # throw_parameters' notes); the other four joints are recovered from the frames
    arm, throw, t = swings
    _write_csv(tmp_path / "throws.csv", arm, throw, t)
    recorded = read_throws_csv(tmp_path / "throws.csv")
    start = throw.q + np.array([0.2, -0.2, 0.2, -0.2, 0.0])
    for i, p in enumerate(throw_parameters(recorded, arm, start)):
        np.testing.assert_allclose(p.q, throw.q[i], atol=1e-4)
        np.testing.assert_allclose(p.release_position_m, throw.release_position_m[i],
                                   atol=1e-4)
        v = throw.release_velocity_mps[i]
        assert np.linalg.norm(p.release_velocity_mps - v) < 0.05 * np.linalg.norm(v)
    unseen = throw_parameters(recorded, arm, throw.q + np.array([0, 0, 0, 0, 0.1]))
    for i, p in enumerate(unseen):  # the wrist keeps its start: 0.1 rad off
        np.testing.assert_allclose(p.q[:4], throw.q[i, :4], atol=1e-4)
        assert p.q[4] - throw.q[i, 4] == pytest.approx(0.1, abs=1e-6)


# ------------------------------------------------------------------------------ XDF


def test_xdf_stream_and_markers_give_what_the_csv_gives(tmp_path, swings):
    arm, throw, t = swings
    frames = [_frames(arm, throw.q[i], throw.qdot[i], t) for i in range(2)]
    times = np.r_[100.0 + t, 105.0 + t]
    # the release marker falls between the release frame and the next one
    write_xdf(tmp_path / "session.xdf", [
        numeric_stream("kinect", "MoCap", times, np.concatenate(frames), FPS),
        marker_stream([100.0 + 0.3 / FPS, 105.0 + 0.3 / FPS], ["release"] * 2)])
    got = read_throws_xdf(tmp_path / "session.xdf")
    _write_csv(tmp_path / "throws.csv", arm, throw, t)
    ref = read_throws_csv(tmp_path / "throws.csv")
    assert len(got) == 2
    for g, r in zip(got, ref, strict=True):
        # the CSV's times carry 6 decimals, the XDF's full doubles
        np.testing.assert_allclose(g.action_vector, r.action_vector, rtol=1e-3, atol=1e-6)


# ------------------------------------------------------------------------ bad input


def test_bad_recordings_name_the_problem(tmp_path, swings):
    arm, throw, t = swings
    good = tmp_path / "throws.csv"
    _write_csv(good, arm, throw, t)
    text = good.read_text().splitlines()
    cases = {
        "no_wrist": ([text[0].replace("wrist_z", "wrist_w")] + text[1:], "wrist_z"),
        "two_releases": ([text[0], text[1].rsplit(",", 1)[0] + ",1"] + text[2:],
                         "2 release frames"),
        "first_frame": ([text[0], text[len(t)]], "first frame"),
        "nan": ([text[0]] + text[1:len(t)] + [text[len(t)].replace(
            text[len(t)].split(",")[3], "nan", 1)], "not a number"),
        "word": ([text[0], text[1].replace(text[1].split(",")[2], "abc", 1)] + text[2:],
                 "row 2"),
    }
    for name, (lines, message) in cases.items():
        path = tmp_path / f"{name}.csv"
        path.write_text("\n".join(lines) + "\n")
        with pytest.raises(InputError, match=message):
            read_throws_csv(path)
    with pytest.raises(InputError, match="cannot be read"):
        read_throws_csv(tmp_path / "missing.csv")
    (tmp_path / "cut.xdf").write_bytes(b"XDF:\x04")
    with pytest.raises(InputError, match="cut.xdf"):
        read_throws_xdf(tmp_path / "cut.xdf")
