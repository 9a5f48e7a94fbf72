"""MuJoCo throws per second of the Jaco scene on one core, and IK solves per second.

Run from the repository root::

    .venv/bin/python benchmarks/bench_jaco.py [--throws 360] [--ik 300]
        [--reachable 2000] [--seed 0] [--json]

The process pins itself to one CPU core (``os.sched_setaffinity``) where the system
allows it. A *throw* is what :mod:`neurocoach.experiments.seed000.robot_evaluate` does per
throw: the Jaco's swing with the ball carried (``windup_s`` 0.02 s), the release, and
MuJoCo's flight with drag and contacts until the ball is in the box, on the floor or
at rest. The throws are aimed lobs (45-60 deg) at the ring centre of every one of the 36
states' boxes, with the closed loop's execution noise, so flights, rim hits and misses
are all in the mix. Both wall-clock and process CPU time are reported (the machine is
shared; CPU time is the fairer figure there); the issue's target is 50 throws per
second. IK (per CPU second): position-only solves (what a throw needs) for release
points within a human's reach, full 6-D pose solves from a perturbed start, and the
share of poses of postures drawn inside the limits that are solved from ``HOME_Q``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np
from scipy.optimize import brentq

TARGET_THROWS_PER_S = 50.0


def _aimed_velocity(start, target_xy, elevation_rad, box):
    from neurocoach.world.ring_throw import simulate_throws

    along = np.asarray(target_xy) - start[:2]
    distance = np.linalg.norm(along)
    unit = along / distance

    def velocity(speed):
        return np.array([*(speed * np.cos(elevation_rad) * unit), speed * np.sin(elevation_rad)])

    def shortfall(speed):
        out = simulate_throws(start[None], velocity(speed)[None], box)
        if not np.isfinite(out.miss_radial_m[0]):
            return -distance
        return float(np.dot(out.crossing_point_m[0, :2] - start[:2], unit)) - distance

    return velocity(brentq(shortfall, 0.5, 15.0, xtol=1e-8))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--throws", type=int, default=360)
    parser.add_argument("--ik", type=int, default=300)
    parser.add_argument("--reachable", type=int, default=2000,
                        help="poses drawn from postures inside the limits, solved from HOME_Q")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})

    from neurocoach.people.throw_parameters import ThrowParameters
    from neurocoach.people.throwers import (
        ROBOT_EXECUTION_NOISE_FRACTION,
        ROBOT_EXECUTION_NOISE_RAD,
    )
    from neurocoach.robot.jaco import HOME_Q, JOINT_LIMITS_RAD, throw_to_joints
    from neurocoach.robot.jaco_scene import JacoThrowScene
    from neurocoach.world.ring_throw import N_STATES, draw_configurations, ring_centre_m

    rng = np.random.default_rng(args.seed)
    scene = JacoThrowScene()
    release = np.array([0.3, -0.25, 1.3])
    states = np.arange(args.throws) % N_STATES
    boxes = draw_configurations(states, rng)
    q = np.empty((args.throws, 6))
    qdot = np.empty((args.throws, 6))
    for i in range(args.throws):
        box = boxes.subset(np.array([i]))
        pan = float(box.pan_rad[0])
        c, s = np.cos(pan), np.sin(pan)
        start = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]) @ release
        v = _aimed_velocity(start, ring_centre_m(box)[0, :2],
                            np.radians(rng.uniform(45, 60)), box)
        planned = throw_to_joints(ThrowParameters(np.zeros(5), np.zeros(5), release,
                                                  np.array([[c, s, 0], [-s, c, 0], [0, 0, 1.0]])
                                                  @ v), pan)
        q[i] = planned.q + ROBOT_EXECUTION_NOISE_RAD * rng.standard_normal(6)
        qdot[i] = planned.qdot * (1 + ROBOT_EXECUTION_NOISE_FRACTION * rng.standard_normal(6))
    q = np.clip(q, JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1])

    scene.throw(q[:5], qdot[:5], boxes.subset(np.arange(5)))  # warm-up
    wall, cpu = time.perf_counter(), time.process_time()
    out = scene.throw(q, qdot, boxes)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu

    robot = scene.robot
    points = np.array([0.0, 0.0, robot.base_position_m[2] + 0.2755]) + rng.uniform(
        [0.05, -0.45, -0.45], [0.5, 0.1, 0.3], size=(args.ik, 3))
    ik_cpu = time.process_time()
    solved = 0
    for p in points:
        try:
            robot.inverse(p, position_only=True)
            solved += 1
        except ValueError:
            pass
    ik_cpu = time.process_time() - ik_cpu
    lim = JOINT_LIMITS_RAD.copy()
    lim[[0, 3, 4, 5]] = [-np.pi, np.pi]
    poses = rng.uniform(lim[:, 0], lim[:, 1], size=(args.ik // 3, 6))
    pose_cpu = time.process_time()
    for x in poses:
        robot.inverse(robot.forward(x), np.clip(x + rng.normal(0, 0.2, 6), lim[:, 0], lim[:, 1]))
    pose_cpu = time.process_time() - pose_cpu
    # Issue 24 item 8, the review's method: postures inside the limits, their poses by
    # forward kinematics, each solved from the default start.
    drawn = rng.uniform(JOINT_LIMITS_RAD[:, 0], JOINT_LIMITS_RAD[:, 1], size=(args.reachable, 6))
    reachable_cpu = time.process_time()
    reachable_solved, worst_m = 0, 0.0
    for x in drawn:
        T = robot.forward(x)
        try:
            found = robot.forward(robot.inverse(T))
        except ValueError:
            continue
        reachable_solved += 1
        worst_m = max(worst_m, float(np.linalg.norm(found[:3, 3] - T[:3, 3])))
    reachable_cpu = time.process_time() - reachable_cpu

    result = {
        "throws": args.throws,
        "throws_per_second_wall": args.throws / wall,
        "throws_per_second_cpu": args.throws / cpu,
        "target_throws_per_second": TARGET_THROWS_PER_S,
        "ratio_to_target_cpu": args.throws / cpu / TARGET_THROWS_PER_S,
        "mean_flight_time_s": float(out.flight_time_s.mean()),
        "success_rate": float(out.success.mean()),
        "ik_position_solves_per_cpu_second": args.ik / ik_cpu,
        "ik_position_solved_fraction": solved / args.ik,
        "ik_pose_solves_per_cpu_second": len(poses) / pose_cpu,
        "ik_reachable_poses": args.reachable,
        "ik_reachable_solved_fraction": reachable_solved / args.reachable,
        "ik_reachable_worst_error_mm": 1e3 * worst_m,
        "ik_reachable_solves_per_cpu_second": args.reachable / reachable_cpu,
        "home_q_deg": np.degrees(HOME_Q).tolist(),
        "machine": platform.processor() or platform.machine(),
        "python": sys.version.split()[0],
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"MuJoCo Jaco throws: {result['throws_per_second_cpu']:.1f}/s CPU, "
              f"{result['throws_per_second_wall']:.1f}/s wall over {args.throws} throws "
              f"(target {TARGET_THROWS_PER_S:.0f}/s: ratio {result['ratio_to_target_cpu']:.2f}; "
              f"mean simulated flight {result['mean_flight_time_s']:.2f} s, "
              f"in the box {result['success_rate']:.2f})")
        print(f"IK, position only: {result['ik_position_solves_per_cpu_second']:.0f} solves "
              f"per CPU second ({result['ik_position_solved_fraction']:.2f} of targets "
              f"reachable); full pose: {result['ik_pose_solves_per_cpu_second']:.0f} per CPU "
              "second")
        print(f"IK, poses of postures inside the limits, from HOME_Q: "
              f"{result['ik_reachable_solved_fraction']:.4f} of {args.reachable} solved "
              f"(goal 0.995), worst {result['ik_reachable_worst_error_mm']:.3f} mm, "
              f"{result['ik_reachable_solves_per_cpu_second']:.1f} per CPU second")
    return 0


if __name__ == "__main__":
    sys.exit(main())
