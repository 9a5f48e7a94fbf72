"""Seed 000's ball flight: cost and accuracy of the default integration step.

``python benchmarks/bench_ring_throw.py [--lobs 50] [--repeats 20]`` flies random
underarm lobs with :func:`neurocoach.world.ring_throw.simulate_throws` at the default
step (``RingThrowGeometry.dt_s``) and at the 5 ms reference it replaced, and prints for
each the largest error of the ring-height crossing (position, m; time, s) against
:func:`scipy.integrate.solve_ivp` (DOP853, rtol = atol = 1e-12), and the time of one
single-ball flight (where the per-step overhead weighs most; batched flights, as the
closed loop also flies, are not timed here), with the ratio of the reference's time to
the default's.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from scipy.integrate import solve_ivp

from neurocoach.world.ring_throw import DEFAULT_GEOMETRY, RingConfiguration, simulate_throws

REFERENCE_DT_S = 0.005


def _lobs(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    p0 = np.column_stack([rng.uniform(0.2, 0.5, n), rng.uniform(-0.3, 0.3, n),
                          rng.uniform(1.0, 1.4, n)])
    v0 = np.column_stack([rng.uniform(3.0, 6.0, n), rng.uniform(-1.0, 1.0, n),
                          rng.uniform(0.5, 3.0, n)])
    return p0, v0


def _reference(p0: np.ndarray, v0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    g = DEFAULT_GEOMETRY
    gravity = np.array([0.0, 0.0, -g.gravity_mps2])

    def rhs(_t, y):
        v = y[3:]
        return np.concatenate([v, gravity - g.drag_per_m * np.linalg.norm(v) * v])

    def down_through_ring_height(_t, y):
        return y[2] - g.ring_height_m

    down_through_ring_height.direction = -1
    down_through_ring_height.terminal = True
    points, times = [], []
    for p, v in zip(p0, v0, strict=True):
        sol = solve_ivp(rhs, (0.0, g.max_flight_time_s), np.concatenate([p, v]),
                        method="DOP853", rtol=1e-12, atol=1e-12,
                        events=down_through_ring_height)
        points.append(sol.y_events[0][0][:3])
        times.append(sol.t_events[0][0])
    return np.array(points), np.array(times)


def _config(n: int) -> RingConfiguration:
    return RingConfiguration(np.full(n, 1.8), np.zeros(n), np.zeros(n))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lobs", type=int, default=50)
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    p0, v0 = _lobs(args.lobs)
    points, times = _reference(p0, v0)
    one_ms = {}
    for dt in (DEFAULT_GEOMETRY.dt_s, REFERENCE_DT_S):
        geometry = dataclasses.replace(DEFAULT_GEOMETRY, dt_s=dt)
        out = simulate_throws(p0, v0, _config(args.lobs), geometry)
        position_err = float(np.abs(out.crossing_point_m - points).max())
        time_err = float(np.abs(out.flight_time_s - times).max())
        start = time.perf_counter()
        for k in range(args.repeats):
            simulate_throws(p0[k % args.lobs][None], v0[k % args.lobs][None], _config(1),
                            geometry)
        one_ms[dt] = 1e3 * (time.perf_counter() - start) / args.repeats
        print(f"dt {1e3 * dt:4.1f} ms: crossing error <= {position_err:.2e} m, "
              f"{time_err:.2e} s over {args.lobs} lobs; one ball {one_ms[dt]:.2f} ms a flight")
    print(f"the default step is {one_ms[REFERENCE_DT_S] / one_ms[DEFAULT_GEOMETRY.dt_s]:.2f} "
          f"x faster than {1e3 * REFERENCE_DT_S:g} ms")


if __name__ == "__main__":
    main()
