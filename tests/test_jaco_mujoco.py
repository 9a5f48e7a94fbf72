"""The Jaco throwing in MuJoCo: drag, flight against the ring-throw solver, the box, the
release, and bad input."""

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq

from neurocoach._validate import InputError
from neurocoach.people.throw_parameters import ThrowParameters
from neurocoach.robot import jaco_scene as js
from neurocoach.robot.jaco import throw_to_joints
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    RingConfiguration,
    RingThrowGeometry,
    draw_configurations,
    opening_normal,
    ring_centre_m,
    simulate_throws,
)

RELEASE = np.array([0.3, -0.25, 1.3])


@pytest.fixture(scope="module")
def scene():
    return js.JacoThrowScene()


def one_box(distance_m, tilt_deg, pan_deg):
    return RingConfiguration(np.array([distance_m]), np.radians([tilt_deg]),
                             np.radians([pan_deg]))


def aim(target_xy, elevation_deg, height_m=DEFAULT_GEOMETRY.ring_height_m, start=RELEASE):
    """Release velocity whose ballistic flight descends through ``height_m`` at ``target_xy``."""
    geometry = RingThrowGeometry(ring_height_m=height_m)
    along = np.asarray(target_xy, float) - start[:2]
    distance = np.linalg.norm(along)
    unit = along / distance
    el = np.radians(elevation_deg)
    box = one_box(1.0, 0.0, 0.0)

    def velocity(speed):
        return np.array([*(speed * np.cos(el) * unit), speed * np.sin(el)])

    def shortfall(speed):
        out = simulate_throws(start[None], velocity(speed)[None], box, geometry)
        if not np.isfinite(out.miss_radial_m[0]):
            return -distance
        return float(np.dot(out.crossing_point_m[0, :2] - start[:2], unit)) - distance

    return velocity(brentq(shortfall, 0.5, 15.0, xtol=1e-10))


def test_fluid_drag_is_the_ring_throw_worlds_quadratic_drag(scene):
    m, d = scene.model, scene.data
    mujoco.mj_resetData(m, d)
    v = np.array([3.0, -1.0, 2.5])
    d.qvel[scene._ball_dof:scene._ball_dof + 3] = v
    mujoco.mj_forward(m, d)
    force = d.qfrc_fluid[scene._ball_dof:scene._ball_dof + 3]
    k = DEFAULT_GEOMETRY.drag_per_m
    np.testing.assert_allclose(force / DEFAULT_GEOMETRY.ball_mass_kg,
                               -k * np.linalg.norm(v) * v, rtol=1e-9)
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    assert np.all(d.qfrc_fluid[scene._ball_dof:scene._ball_dof + 6] == 0.0)  # no buoyancy


def test_mujoco_flight_lands_within_1cm_of_the_ballistic_solver(scene):
    rng = np.random.default_rng(5)
    n = 12
    boxes = draw_configurations(rng.integers(36, size=n), rng)
    speed = rng.uniform(3.0, 6.5, n)
    el = np.radians(rng.uniform(20.0, 60.0, n))
    az = rng.uniform(-0.3, 0.5, n)
    v = np.stack([speed * np.cos(el) * np.cos(az), speed * np.cos(el) * np.sin(az),
                  speed * np.sin(el)], axis=1)
    p = np.tile(RELEASE, (n, 1))
    ours = scene.throw(None, None, boxes, release_state=(p, v))
    theirs = simulate_throws(p, v, boxes)
    free = ~ours.contact_before_crossing & np.isfinite(theirs.miss_radial_m)
    assert free.sum() >= 8
    diff = np.linalg.norm(ours.crossing_point_m[free] - theirs.crossing_point_m[free], axis=1)
    assert diff.max() < 0.01
    np.testing.assert_allclose(ours.miss_radial_m[free], theirs.miss_radial_m[free], atol=0.01)


@pytest.mark.parametrize("distance_ft, tilt_deg, pan_deg, elevation_deg",
                         [(4, 5.0, -8.0, 45.0), (6, 15.0, 10.0, 55.0), (7, 25.0, 22.0, 60.0)])
def test_ball_aimed_through_the_opening_goes_in(scene, distance_ft, tilt_deg, pan_deg,
                                                elevation_deg):
    box = one_box(distance_ft * 0.3048, tilt_deg, pan_deg)
    v = aim(ring_centre_m(box)[0, :2], elevation_deg)
    assert simulate_throws(RELEASE[None], v[None], box).success[0]
    out = scene.throw(None, None, box, release_state=(RELEASE[None], v[None]))
    assert out.success[0]
    assert out.miss_radial_m[0] < 0.01


def test_ball_aimed_at_the_wall_does_not_go_in(scene):
    box = one_box(5 * 0.3048, 0.0, 0.0)
    near_wall_x = ring_centre_m(box)[0, 0] - js.BOX_HALF_WIDTH_M
    # a flat throw that would pass the near wall's plane halfway down the box
    v = aim([near_wall_x, 0.0], 10.0, height_m=DEFAULT_GEOMETRY.ring_height_m - 0.15)
    out = scene.throw(None, None, box, release_state=(RELEASE[None], v[None]))
    assert not out.success[0]
    # its first contact is the wall: the ball centre a radius in front of its face
    assert abs(out.landing_point_m[0, 0] - (near_wall_x - DEFAULT_GEOMETRY.ball_radius_m)) < 0.01
    assert 0.3 < out.landing_point_m[0, 2] < 0.6


def test_a_rim_graze_inside_one_step_counts_as_a_contact(scene):
    """A release found in a robot run: the ball clips the rim only inside RK4's stages
    (``data.ncon`` is 0 after every step), and is deflected by 5 mm; it must be flagged."""
    p = np.array([0.5056017759214422, -0.35314465731205463, 1.0627061368334878])
    v = np.array([2.6501804039617154, 0.4798827139209439, 1.458662407025515])
    box = RingConfiguration(np.array([1.8288]), np.array([0.10482371739123571]),
                            np.array([-0.0597851449031834]))
    out = scene.throw(None, None, box, release_state=(p[None], v[None]))
    ballistic = simulate_throws(p[None], v[None], box)
    assert np.linalg.norm(out.crossing_point_m[0] - ballistic.crossing_point_m[0]) > 0.003
    assert out.contact_before_crossing[0]
    assert np.isfinite(out.landing_point_m[0]).all()


def test_ball_on_the_top_plate_stays_out_and_inside_the_rim_falls_in(scene):
    box = one_box(5 * 0.3048, 0.0, 0.0)
    centre = ring_centre_m(box)[0]
    down = np.array([[0.0, 0.0, -0.5]])
    for offset, inside in ((0.0, True), (0.05, True), (0.13, False), (0.18, False)):
        start = centre + np.array([0.0, offset, 0.2])
        out = scene.throw(None, None, box, release_state=(start[None], down))
        assert out.success[0] == inside, offset
        if not inside:  # it lies on the plate where it fell, and is measured there
            assert out.miss_radial_m[0] == pytest.approx(offset, abs=0.005)
            assert out.flight_time_s[0] < 1.0  # stopped once at rest


def test_the_arm_releases_the_ball_with_the_planned_state(scene):
    box = one_box(5 * 0.3048, 10.0, 12.0)
    pan = float(box.pan_rad[0])
    world_v = aim(ring_centre_m(box)[0, :2], 50.0,
                  start=ThrowParameters(np.zeros(5), np.zeros(5), RELEASE, np.ones(3))
                  .rotated(pan).release_position_m)
    c, s = np.cos(-pan), np.sin(-pan)
    unturn = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    planned = throw_to_joints(ThrowParameters(np.zeros(5), np.zeros(5), RELEASE,
                                              unturn @ world_v), pan)
    out = scene.throw(planned.q[None], planned.qdot[None], box)
    np.testing.assert_allclose(out.release_position_m[0], planned.release_position_m, atol=0.002)
    np.testing.assert_allclose(out.release_velocity_mps[0], planned.release_velocity_mps,
                               atol=0.01)
    assert out.success[0]


def test_box_is_placed_and_tilted_as_the_ring_throw_world(scene):
    for tilt, pan in ((0.0, 0.0), (0.3, -0.2), (0.5, 0.45)):
        box = one_box(1.7, np.degrees(tilt), np.degrees(pan))
        scene.set_box(1.7, tilt, pan)
        mujoco.mj_kinematics(scene.model, scene.data)
        body = scene.model.body("box").id
        np.testing.assert_allclose(scene.data.xpos[body], ring_centre_m(box)[0], atol=1e-12)
        z_axis = scene.data.xmat[body].reshape(3, 3)[:, 2]
        np.testing.assert_allclose(z_axis, opening_normal(box)[0], atol=1e-12)


def test_top_plate_pieces_tile_the_square_minus_the_opening_polygon():
    R, L, n = DEFAULT_GEOMETRY.opening_radius_m, js.BOX_HALF_WIDTH_M, js.N_RING_SEGMENTS
    pieces = js._plate_wedges(R, L, n)

    def area(poly):
        x, y = poly[:, 0], poly[:, 1]
        return 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))

    polygon = n * R**2 * np.tan(np.pi / n)
    assert sum(area(p) for p in pieces) == pytest.approx(4 * L**2 - polygon, rel=1e-12)
    for poly in pieces:  # convex (MuJoCo meshes are convex hulls)
        edges = np.roll(poly, -1, axis=0) - poly
        cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
        assert np.all(cross >= -1e-15) or np.all(cross <= 1e-15)


def test_throw_refuses_bad_input(scene):
    box = one_box(1.5, 0.0, 0.0)
    q = np.radians([180.0, 225.0, 90.0, 0.0, 180.0, 0.0])
    with pytest.raises(InputError, match=r"shape \(1, 6\)"):
        scene.throw(q[None, :5], np.zeros((1, 5)), box)
    with pytest.raises(InputError, match="finite"):
        scene.throw(np.full((1, 6), np.nan), np.zeros((1, 6)), box)
    bad = q.copy()
    bad[2] = np.radians(5.0)  # joint 3 stops at 19 deg
    with pytest.raises(InputError, match=r"joint 3\) must lie in \[19.0, 341.0\] deg"):
        scene.throw(bad[None], np.zeros((1, 6)), box)
    with pytest.raises(InputError, match="release_state"):
        scene.throw(None, None, box, release_state=(np.zeros((2, 3)), np.zeros((2, 3))))
    with pytest.raises(InputError, match="windup_s"):
        scene.throw(q[None], np.zeros((1, 6)), box, windup_s=-1.0)
    with pytest.raises(InputError, match="q must be a finite array"):
        scene.end_effector_position(np.zeros(4))
