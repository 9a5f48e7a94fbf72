"""PrecisionBall renders offscreen frames through MuJoCo's EGL backend (skipped without EGL)."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

_SCRIPT = textwrap.dedent(
    """
    import json, os, sys
    os.environ["MUJOCO_GL"] = "egl"
    import mujoco
    try:
        probe = mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 16, 16)
        probe.close()
    except Exception as exc:  # no EGL device or library: nothing to test here
        print(f"EGL unavailable: {type(exc).__name__}: {exc}".splitlines()[0])
        sys.exit(3)
    import numpy as np
    import gymnasium
    import neurocoach.world
    env = gymnasium.make("neurocoach/PrecisionBall-v0", render_mode="rgb_array",
                         width=160, height=120)
    env.reset(seed=0)
    first = env.render()
    for _ in range(6):
        env.step(np.array([1.0, 0.0, 0.0], dtype=np.float32))
    second = env.render()
    game = gymnasium.make("neurocoach/PrecisionBallGame-v0", render_mode="rgb_array",
                          width=64, height=48)
    game.reset(seed=0)
    third = game.render()
    env.close(); game.close()
    print(json.dumps({"shape": list(first.shape), "dtype": str(first.dtype),
                      "std": float(first.std()), "moved": float(np.abs(
                          first.astype(int) - second.astype(int)).mean()),
                      "game_shape": list(third.shape)}))
    """
)


def test_rgb_array_frames_come_from_egl():
    env = dict(os.environ, MUJOCO_GL="egl")
    proc = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True,
                          env=env, timeout=120)
    if proc.returncode == 3:
        pytest.skip(proc.stdout.strip() or "EGL unavailable")
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["shape"] == [120, 160, 3] and out["dtype"] == "uint8"
    assert out["std"] > 5.0  # a scene, not a blank frame
    assert out["moved"] > 0.1  # the arm moved between the two frames
    assert out["game_shape"] == [48, 64, 3]


def test_render_without_a_render_mode_returns_none():
    from neurocoach.world.precision_ball.env import PrecisionBallEnv

    env = PrecisionBallEnv()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode=None"):
        assert env.render() is None
