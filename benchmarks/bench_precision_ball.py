"""Environment steps per second of PrecisionBall beside Gymnasium-Robotics' FetchSlide-v4.

Run from the repository root::

    MUJOCO_GL=egl .venv/bin/python benchmarks/bench_precision_ball.py [--steps 3000]
        [--seed 0] [--anchors 50] [--json]

Every environment is stepped, unwrapped, with uniform random actions from its own
action space (seeded) and reset whenever an episode ends (FetchSlide every 50 steps,
its registered time limit). All are measured in one process, in ``--rounds``
interleaved rounds (so a change of machine load hits all alike); the rate printed is
the median over rounds, the ratio the median of the per-round ratios:

* ``PrecisionBall-v0`` (stage 3: jack, red ball, 2 opponent balls: 4 balls),
* ``PrecisionBall-v0`` with ``n_opponent=4`` (6 balls),
* ``PrecisionBallGame-v0`` started from a board with the jack, 3 red and 4 blue balls
  already played, so the robot's fourth ball makes nine on the court (each episode is
  that one throw),
* ``FetchSlide-v4``, the reference: 20 simulator steps per action against our 25.

FetchSlide on this project's mujoco: gymnasium-robotics 1.4.2's joint helpers compare
``model.jnt_type[i]`` (a NumPy integer) with ``mujoco.mjtJoint`` members by ``in``,
which since mujoco 3.12 (pybind11 3) compares from the enum's side and is always
false, so ``FetchSlide-v4`` dies on an ``AssertionError`` at construction. The fix
merged upstream casts the joint type to ``int`` before comparing; :func:`apply_shim`
applies that fix to the four helpers here, in this benchmark only (the project never
uses gymnasium-robotics' env classes). If FetchSlide still cannot run, the reason is
printed instead of its rate.

``--anchors N`` also measures the random-policy and oracle anchors
(:func:`neurocoach.world.precision_ball.oracle.measure_anchors`) on N episodes of each
stage, on the default court.
"""

from __future__ import annotations

import argparse
import json
import logging
import platform
import sys
import time
from typing import Any

import numpy as np

logger = logging.getLogger("bench_precision_ball")


def apply_shim() -> None:
    """Patch gymnasium-robotics' joint helpers with the upstream ``int(jnt_type)`` fix."""
    import mujoco
    from gymnasium_robotics.utils import mujoco_utils

    def width(model, joint_id: int, free: int, ball: int) -> int:
        kind = int(model.jnt_type[joint_id])
        if kind == int(mujoco.mjtJoint.mjJNT_FREE):
            return free
        if kind == int(mujoco.mjtJoint.mjJNT_BALL):
            return ball
        assert kind in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
        return 1

    def joint(model, name: str) -> int:
        joint_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert joint_id != -1, f"Joint with name '{name}' is not part of the model!"
        return joint_id

    def set_joint_qpos(model, data, name, value):
        j = joint(model, name)
        a = model.jnt_qposadr[j]
        data.qpos[a:a + width(model, j, 7, 4)] = value

    def set_joint_qvel(model, data, name, value):
        j = joint(model, name)
        a = model.jnt_dofadr[j]
        data.qvel[a:a + width(model, j, 6, 3)] = value

    def get_joint_qpos(model, data, name):
        j = joint(model, name)
        a = model.jnt_qposadr[j]
        return data.qpos[a:a + width(model, j, 7, 4)].copy()

    def get_joint_qvel(model, data, name):
        j = joint(model, name)
        a = model.jnt_dofadr[j]
        return data.qvel[a:a + width(model, j, 6, 3)].copy()

    mujoco_utils.set_joint_qpos = set_joint_qpos
    mujoco_utils.set_joint_qvel = set_joint_qvel
    mujoco_utils.get_joint_qpos = get_joint_qpos
    mujoco_utils.get_joint_qvel = get_joint_qvel


def make_fetch_slide() -> tuple[Any | None, str]:
    """FetchSlide-v4 (unwrapped) and how it was made, or None and why it could not be."""
    import gymnasium
    import gymnasium_robotics

    gymnasium.register_envs(gymnasium_robotics)
    try:
        return gymnasium.make("FetchSlide-v4").unwrapped, "as released"
    except AssertionError:
        pass
    apply_shim()
    try:
        return gymnasium.make("FetchSlide-v4").unwrapped, "with the upstream int(jnt_type) shim"
    except Exception as exc:  # noqa: BLE001 - the reference is optional
        return None, f"FetchSlide-v4 could not run even with the shim: {type(exc).__name__}: {exc}"


class Runner:
    """Steps one env with seeded random actions, resetting when an episode ends."""

    def __init__(self, env, seed: int, episode_steps: int | None = None,
                 reset_options=None) -> None:
        self.env, self.episode_steps, self.reset_options = env, episode_steps, reset_options
        self.rng = np.random.default_rng(seed)
        env.action_space.seed(seed)
        env.reset(seed=seed, options=self._options())
        self.in_episode = 0

    def _options(self):
        return self.reset_options(self.rng) if self.reset_options else None

    def steps_per_second(self, n_steps: int) -> float:
        """Random-action env steps per second over ``n_steps`` steps (resets included)."""
        env = self.env
        start = time.perf_counter()
        for _ in range(n_steps):
            _, _, term, trunc, _ = env.step(env.action_space.sample())
            self.in_episode += 1
            if term or trunc or (self.episode_steps is not None
                                 and self.in_episode >= self.episode_steps):
                env.reset(options=self._options())
                self.in_episode = 0
        return n_steps / (time.perf_counter() - start)


def nine_ball_board(rng: np.random.Generator) -> dict[str, Any]:
    """Jack, 3 red and 4 blue balls at random clear spots of the court (m)."""
    from neurocoach.world.precision_ball.scene import COURT_SPAWN, GRIPPER_START, RED_SPAWN

    spots: list[np.ndarray] = []
    while len(spots) < 8:
        xy = COURT_SPAWN.sample(rng)
        if RED_SPAWN.contains(xy) or np.linalg.norm(xy - np.asarray(GRIPPER_START[:2])) < 0.25:
            continue
        if all(np.linalg.norm(xy - p) > 0.14 for p in spots):
            spots.append(xy)
    return {"jack_xy": spots[0], "red_xy": np.array(spots[1:4]), "blue_xy": np.array(spots[4:])}


def run(n_steps: int, seed: int, rounds: int) -> dict[str, Any]:
    """Measure every environment in ``rounds`` interleaved rounds; return median rates
    and the median of the per-round ratios to FetchSlide (robust to load changes)."""
    import mujoco

    from neurocoach.world.precision_ball.env import PrecisionBallEnv
    from neurocoach.world.precision_ball.game import PrecisionBallGameEnv

    rows: dict[str, Any] = {}
    fetch, how = make_fetch_slide()
    ours = {
        "PrecisionBall-v0 stage 3 (4 balls)": (PrecisionBallEnv(stage=3), None),
        "PrecisionBall-v0 stage 3, n_opponent=4 (6 balls)": (
            PrecisionBallEnv(stage=3, n_opponent=4), None),
        "PrecisionBallGame-v0, nine balls on the court": (PrecisionBallGameEnv(), nine_ball_board),
    }
    runners = {name: Runner(env, seed, reset_options=options)
               for name, (env, options) in ours.items()}
    if fetch is not None:
        runners["FetchSlide-v4"] = Runner(fetch, seed, episode_steps=50)
    chunk = max(n_steps // rounds, 1)
    rates: dict[str, list[float]] = {name: [] for name in runners}
    for runner in runners.values():
        runner.steps_per_second(min(chunk, 100))  # warm up
    for _ in range(rounds):
        for name, runner in runners.items():
            rates[name].append(runner.steps_per_second(chunk))
    fetch_rates = rates.pop("FetchSlide-v4", None)
    fetch_rate = float(np.median(fetch_rates)) if fetch_rates else None
    for name, values in rates.items():
        ratio = (float(np.median(np.array(values) / np.array(fetch_rates)))
                 if fetch_rates else None)
        rows[name] = {"steps_per_s": float(np.median(values)), "ratio_to_fetch_slide": ratio}
    for env, _ in ours.values():
        env.close()
    return {"fetch_slide_v4": {"steps_per_s": fetch_rate, "made": how},
            "precision_ball": rows, "n_steps": n_steps, "rounds": rounds, "seed": seed,
            "versions": {"mujoco": mujoco.__version__, "python": platform.python_version()}}


def main(argv: list[str] | None = None) -> int:
    """Print the benchmark (and optionally the anchors)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000, help="steps per environment")
    parser.add_argument("--rounds", type=int, default=10,
                        help="interleaved rounds (each env steps/rounds steps per round)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--anchors", type=int, default=0,
                        help="also measure the random and oracle anchors on N episodes per stage")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    result = run(args.steps, args.seed, args.rounds)
    if args.anchors:
        from neurocoach.world.precision_ball.oracle import measure_anchors

        result["anchors"] = []
        for stage in (1, 2, 3):
            a = measure_anchors(n_episodes=args.anchors, seed=args.seed, stage=stage)
            result["anchors"].append({"stage": stage, "n_episodes": a.n_episodes,
                                      "random_success": a.random_success,
                                      "oracle_success": a.oracle_success,
                                      "random_return": a.random_return,
                                      "oracle_return": a.oracle_return})
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    fs = result["fetch_slide_v4"]
    if fs["steps_per_s"] is None:
        print(f"FetchSlide-v4: not measured ({fs['made']})")
    else:
        print(f"FetchSlide-v4 ({fs['made']}): {fs['steps_per_s']:.0f} steps/s")
    for name, row in result["precision_ball"].items():
        ratio = row["ratio_to_fetch_slide"]
        shown = f", {ratio:.2f} x FetchSlide" if ratio is not None else ""
        print(f"{name}: {row['steps_per_s']:.0f} steps/s{shown}")
    for a in result.get("anchors", []):
        print(f"stage {a['stage']} anchors over {a['n_episodes']} episodes: random "
              f"{a['random_success']:.0%}, oracle {a['oracle_success']:.0%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
