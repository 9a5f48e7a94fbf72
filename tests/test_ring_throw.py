"""Tests of the ring-throw physics (neurocoach.world.ring_throw)."""

import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from neurocoach._validate import InputError
from neurocoach.world.ring_throw import (
    DEFAULT_GEOMETRY,
    FOOT_M,
    N_STATES,
    RingConfiguration,
    draw_configurations,
    opening_normal,
    ring_centre_m,
    simulate_throws,
    state_description,
    state_index,
    state_index_of,
)

G = DEFAULT_GEOMETRY
NO_DRAG = dataclasses.replace(G, drag_coefficient=0.0)


def _config(distance_m, tilt_deg=0.0, pan_deg=0.0, n=1):
    return RingConfiguration(
        np.full(n, distance_m), np.full(n, np.radians(tilt_deg)), np.full(n, np.radians(pan_deg))
    )


def _drag_free_velocity(p0, target, elevation_rad, g=G.gravity_mps2):
    delta = target[:2] - p0[:2]
    dist = np.hypot(*delta)
    lift = p0[2] - target[2] + dist * np.tan(elevation_rad)
    speed = np.sqrt(g * dist**2 / (2 * np.cos(elevation_rad) ** 2 * lift))
    heading = delta / dist
    return speed * np.array([*(heading * np.cos(elevation_rad)), np.sin(elevation_rad)])


def test_state_index_layout_and_description():
    assert N_STATES == 36
    assert state_index(1, 2, 0) == (1 * 3 + 2) * 3 + 0
    desc = state_description(int(state_index(3, 1, 2)))
    assert desc == {"distance_ft": 7, "tilt_deg": (10.0, 20.0), "pan_deg": (15.0, 30.0)}
    with pytest.raises(InputError, match="state_index"):
        state_description(36)


def test_draw_configurations_stay_in_their_bins():
    rng = np.random.default_rng(0)
    states = np.repeat(np.arange(N_STATES), 20)
    cfg = draw_configurations(states, rng)
    assert np.array_equal(state_index_of(cfg.distance_m, cfg.tilt_rad, cfg.pan_rad), states)
    assert set(np.round(cfg.distance_m / FOOT_M, 9)) == {4.0, 5.0, 6.0, 7.0}
    with pytest.raises(InputError):
        draw_configurations(np.array([0, 40]), rng)


def test_geometry_of_centre_and_normal():
    cfg = _config(2.0, tilt_deg=30.0, pan_deg=90.0)
    assert np.allclose(ring_centre_m(cfg), [[0.0, 2.0, G.ring_height_m]])
    # the normal leans away from the thrower (+y at pan 90 deg)
    assert np.allclose(opening_normal(cfg), [[0.0, 0.5, np.sqrt(3) / 2]])


def test_drag_free_flight_matches_the_analytic_parabola():
    p0 = np.array([[0.4, -0.2, 1.1], [0.2, 0.1, 1.5], [0.0, 0.0, 0.3]])
    v0 = np.array([[3.0, 0.5, 2.0], [1.5, -0.4, 4.0], [2.0, 0.0, 4.5]])
    out = simulate_throws(p0, v0, _config(1.5, n=3), NO_DRAG)
    g, h = NO_DRAG.gravity_mps2, NO_DRAG.ring_height_m
    # descending root of z0 + vz t - g t^2 / 2 = h
    t = (v0[:, 2] + np.sqrt(v0[:, 2] ** 2 + 2 * g * (p0[:, 2] - h))) / g
    expected = p0 + v0 * t[:, None]
    expected[:, 2] = h
    np.testing.assert_allclose(out.flight_time_s, t, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out.crossing_point_m, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(out.miss_radial_m, np.hypot(expected[:, 0] - 1.5, expected[:, 1]))


def test_dragged_flight_matches_solve_ivp():
    k = G.drag_per_m
    gravity = np.array([0.0, 0.0, -G.gravity_mps2])

    def rhs(_t, y):
        v = y[3:]
        return np.concatenate([v, gravity - k * np.linalg.norm(v) * v])

    def down_through_ring_height(_t, y):
        return y[2] - G.ring_height_m

    down_through_ring_height.direction = -1
    down_through_ring_height.terminal = True

    p0 = np.array([[0.5, -0.2, 1.1], [0.3, 0.2, 1.4]])
    v0 = np.array([[4.0, 0.6, 2.5], [6.0, -1.0, 1.0]])
    out = simulate_throws(p0, v0, _config(1.8, n=2), G)
    for i in range(2):
        sol = solve_ivp(rhs, (0.0, 3.0), np.concatenate([p0[i], v0[i]]), method="DOP853",
                        rtol=1e-12, atol=1e-12, events=down_through_ring_height)
        np.testing.assert_allclose(out.crossing_point_m[i], sol.y_events[0][0][:3], atol=1e-7)
        np.testing.assert_allclose(out.flight_time_s[i], sol.t_events[0][0], atol=1e-8)
    # drag really acts: the same throws fly further without it
    free = simulate_throws(p0, v0, _config(1.8, n=2), NO_DRAG)
    assert np.all(free.crossing_point_m[:, 0] > out.crossing_point_m[:, 0] + 0.01)


def test_ball_aimed_at_the_centre_enters_at_tilt_zero():
    cfg = _config(1.5)
    p0 = np.array([0.3, -0.2, 1.1])
    v0 = _drag_free_velocity(p0, ring_centre_m(cfg)[0], np.radians(35.0))
    out = simulate_throws(p0[None], v0[None], cfg, NO_DRAG)
    assert out.success[0]
    assert out.miss_radial_m[0] < 1e-9
    assert out.entry_offset_m[0] < 1e-9


def test_ball_missing_by_more_than_the_entry_radius_fails():
    cfg = _config(1.5)
    target = ring_centre_m(cfg)[0] + np.array([0.0, G.entry_radius_m + 0.005, 0.0])
    p0 = np.array([0.3, -0.2, 1.1])
    v0 = _drag_free_velocity(p0, target, np.radians(35.0))
    out = simulate_throws(p0[None], v0[None], cfg, NO_DRAG)
    assert not out.success[0]
    assert out.miss_radial_m[0] == pytest.approx(G.entry_radius_m + 0.005, abs=1e-9)


def test_tilt_reduces_success_for_a_fixed_lob():
    # one lob direction, a sweep of speeds spreading the crossings across the opening
    n = 201
    cfg_flat = _config(1.5, tilt_deg=0.0, n=n)
    cfg_tilted = _config(1.5, tilt_deg=25.0, n=n)
    p0 = np.array([0.3, 0.0, 1.1])
    v_centre = _drag_free_velocity(p0, ring_centre_m(cfg_flat)[0], np.radians(30.0))
    v0 = v_centre[None] * np.linspace(0.9, 1.1, n)[:, None]
    flat = simulate_throws(np.tile(p0, (n, 1)), v0, cfg_flat, NO_DRAG)
    tilted = simulate_throws(np.tile(p0, (n, 1)), v0, cfg_tilted, NO_DRAG)
    assert flat.success.sum() > 0
    assert tilted.success.sum() < 0.8 * flat.success.sum()
    # precision ignores tilt: same horizontal miss at the ring height
    np.testing.assert_allclose(flat.miss_radial_m, tilted.miss_radial_m)


def test_ball_arriving_flatter_than_the_tilt_cannot_enter():
    cfg = _config(1.5, tilt_deg=29.0)
    p0 = np.array([0.3, 0.0, 0.7])  # just above the ring: a flat, fast arrival
    v0 = _drag_free_velocity(p0, ring_centre_m(cfg)[0], np.radians(5.0))
    out = simulate_throws(p0[None], v0[None], cfg, NO_DRAG)
    assert out.miss_radial_m[0] < 1e-9
    assert not out.success[0]
    assert simulate_throws(p0[None], v0[None], _config(1.5), NO_DRAG).success[0]


def test_batch_equals_one_by_one():
    rng = np.random.default_rng(7)
    n = 12
    cfg = draw_configurations(rng.integers(0, N_STATES, n), rng)
    p0 = np.column_stack([rng.uniform(0, 0.6, n), rng.uniform(-0.3, 0.1, n),
                          rng.uniform(0.9, 1.4, n)])
    v0 = np.column_stack([rng.uniform(1.5, 4.0, n), rng.uniform(-0.5, 0.8, n),
                          rng.uniform(0.5, 3.0, n)])
    batch = simulate_throws(p0, v0, cfg)
    for i in range(n):
        one = simulate_throws(p0[i:i + 1], v0[i:i + 1], cfg.subset([i]))
        assert one.success[0] == batch.success[i]
        assert one.miss_radial_m[0] == batch.miss_radial_m[i]
        assert np.array_equal(one.crossing_point_m[0], batch.crossing_point_m[i])
        assert one.flight_time_s[0] == batch.flight_time_s[i]


def test_ball_that_never_reaches_the_ring_height_has_infinite_miss():
    out = simulate_throws([[0.3, 0.0, 0.4]], [[2.0, 0.0, 0.5]], _config(1.5))
    assert not out.success[0]
    assert out.miss_radial_m[0] == np.inf
    assert np.all(np.isnan(out.crossing_point_m[0]))
    assert np.isnan(out.flight_time_s[0])


def test_bad_shapes_raise_input_error():
    with pytest.raises(InputError, match="release_position_m"):
        simulate_throws(np.zeros((2, 2)), np.zeros((2, 3)), _config(1.5, n=2))
    with pytest.raises(InputError, match="one length"):
        simulate_throws(np.zeros((2, 3)), np.zeros((2, 3)), _config(1.5, n=3))
    with pytest.raises(InputError, match="opening_radius_m"):
        dataclasses.replace(G, opening_radius_m=0.01)
