"""Render a GIF of a trained seed 002 policy (run as ``python -m``, with ``MUJOCO_GL=egl``).

Called by :func:`neurocoach.experiments.seed002_figures.write_gif` in a subprocess, so
that MuJoCo's EGL backend is chosen before ``mujoco`` is first imported. The single
argument is a JSON job: ``algo_class``, ``checkpoint`` (a run's ``checkpoint/``
directory), ``stage``, ``condition``, ``seed``, ``frames``, ``size`` (pixels) and
``out``. The last frame is held for a second. Prints a JSON line with ``frames`` (played),
``success`` and ``writer``.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

__all__ = ["render_gif"]


def render_gif(job: dict[str, Any]) -> dict[str, Any]:
    """Play one episode with the policy and write its frames as a GIF; a summary."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    import numpy as np
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from neurocoach.experiments import seed002_agents as agents
    from neurocoach.world.precision_ball_env import PrecisionBallEnv

    ckpt = Path(job["checkpoint"])
    kwargs = agents.env_kwargs(job["stage"], job["condition"], job.get("env_options"))
    env = PrecisionBallEnv(**kwargs, render_mode="rgb_array", width=job["size"],
                           height=job["size"])
    dummy = DummyVecEnv([lambda: PrecisionBallEnv(**kwargs)])
    vn = None
    if (ckpt / "vecnormalize.pkl").exists():
        vn = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), dummy)
        vn.training = False
    model = agents.load_model(job["algo_class"], ckpt / agents.model_file(job["algo_class"]),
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
