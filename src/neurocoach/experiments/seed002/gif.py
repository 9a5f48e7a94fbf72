"""``policy.gif``: one stage episode of a trained seed 002 policy, filmed.

:func:`write_gif` picks the run to film and renders it in a subprocess that runs this
module (``python -m``, with ``MUJOCO_GL=egl``), so that MuJoCo's EGL backend is chosen
before ``mujoco`` is first imported (GLFW needs a display); :func:`render_gif` is that
subprocess's work. The subprocess's single argument is a JSON job:
``algo_class``, ``checkpoint`` (a run's ``checkpoint/`` directory), ``run_id``, ``stage``,
``condition``, ``seed``, ``frames``, ``size`` (pixels) and ``out``. The last frame is
held for a second. Prints a JSON line with ``frames`` (played), ``success`` and
``writer``.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from neurocoach.experiments.seed002 import config as cfg

__all__ = ["render_gif", "write_gif"]

logger = logging.getLogger(__name__)


def _gif_run(results) -> dict[str, Any] | None:
    """The run to film: a DDPG+HER (else any) run of the highest stage, lowest seed first."""
    env_reward = [r for r in results if r["spec"]["eeg_model"] is None]
    plain = [r for r in env_reward if r["spec"]["condition"] == "default:0.1"] or \
        env_reward or list(results)
    if not plain:
        return None
    return sorted(plain, key=lambda r: (-r["spec"]["stage"], r["spec"]["algo"] != "ddpg_her",
                                        r["spec"]["seed_index"]))[0]


def write_gif(directory: Path, results, frames: int = 81, size: int = 200,
              timeout_s: float = 300.0) -> dict[str, Any]:
    """Render ``policy.gif`` of a trained policy in a subprocess (``MUJOCO_GL=egl``).

    Returns
    -------
    dict
        ``path`` (or None), ``run_id``, ``reason`` when no GIF was made.
    """
    run = _gif_run(results)
    if run is None:
        return {"path": None, "reason": "no trained run"}
    directory = Path(directory)
    algo = run["spec"]["algo"]
    ckpt = directory / "runs" / run["run_id"] / "checkpoint"
    job = {"algo_class": cfg.ALGORITHMS[algo]["class"], "checkpoint": str(ckpt),
           "run_id": run["run_id"],
           "env_options": cfg.env_options(cfg.algorithm_settings(algo)),
           "stage": run["spec"]["stage"], "condition": run["spec"]["condition"],
           "seed": int(run["seeds"]["final_base"]), "frames": frames, "size": size,
           "out": str(directory / "policy.gif")}
    env = dict(os.environ, MUJOCO_GL="egl")
    try:
        proc = subprocess.run([sys.executable, "-m", "neurocoach.experiments.seed002.gif",
                               json.dumps(job)], env=env, capture_output=True, text=True,
                              timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return {"path": None, "run_id": run["run_id"], "reason": "timed out"}
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["?"]
        logger.warning("GIF not made: %s", tail[0])
        return {"path": None, "run_id": run["run_id"], "reason": tail[0]}
    return {"path": "policy.gif", "run_id": run["run_id"], **json.loads(proc.stdout)}


def render_gif(job: dict[str, Any]) -> dict[str, Any]:
    """Play one episode with the policy and write its frames as a GIF; a summary."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import numpy as np
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from neurocoach.experiments.seed002 import models
    from neurocoach.experiments.seed002.runs import read_checkpoint_state
    from neurocoach.world.precision_ball.env import PrecisionBallEnv

    ckpt = Path(job["checkpoint"])
    read_checkpoint_state(ckpt, job["run_id"])  # its files must be the run's own
    kwargs = cfg.env_kwargs(job["stage"], job["condition"], job.get("env_options"))
    env = PrecisionBallEnv(**kwargs, render_mode="rgb_array", width=job["size"],
                           height=job["size"])
    dummy = DummyVecEnv([lambda: PrecisionBallEnv(**kwargs)])
    vn = None
    if (ckpt / "vecnormalize.pkl").exists():
        vn = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), dummy)
        vn.training = False
    model = models.load_model(job["algo_class"], ckpt / models.model_file(job["algo_class"]),
                              vn or dummy)
    obs, _ = env.reset(seed=int(job["seed"]))
    frames = [env.render()]
    success, state = False, None
    for k in range(int(job["frames"]) - 1):
        o = vn.normalize_obs(obs) if vn is not None else obs
        action, state = model.predict(o, state=state, episode_start=np.array([k == 0]),
                                      deterministic=True)
        obs, _, term, trunc, info = env.step(np.clip(action, -1.0, 1.0))
        frames.append(env.render())
        if term or trunc:
            success = bool(info["is_success"]) and bool(term)
            break
    env.close()
    fps = env.metadata["render_fps"]
    n_played = len(frames)
    frames += [frames[-1]] * int(fps)  # hold the end for a second
    try:
        import imageio.v2 as imageio

        imageio.mimsave(job["out"], frames, duration=1.0 / fps, loop=0)
        writer = "imageio"
    except ImportError:
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        images[0].save(job["out"], save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)
        writer = "Pillow"
    return {"frames": n_played, "success": success, "writer": writer}


if __name__ == "__main__":
    print(json.dumps(render_gif(json.loads(sys.argv[1]))))
