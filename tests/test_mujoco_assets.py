"""The project's one MuJoCo decision: Fetch assets and the Jaco arm load in one mujoco."""

import mujoco
import numpy as np

from neurocoach.world import assets


def test_fetch_slide_scene_loads_from_the_installed_gymnasium_robotics():
    model = assets.load_model(assets.fetch_slide_xml())
    names = {model.joint(i).name for i in range(model.njnt)}
    assert "robot0:shoulder_pan_joint" in names
    assert "object0:joint" in names
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))


def test_jaco_arm_from_dm_control_has_six_revolute_joints():
    model = assets.load_model(assets.jaco_arm_xml())
    assert model.njnt == 6
    assert all(model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE for i in range(6))
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))


def test_the_assets_are_found_without_importing_their_packages():
    """gymnasium_robotics warns about AdroitHand on every import: its Fetch files are
    found through the import system's spec, not by importing it (nor dm_control)."""
    import subprocess
    import sys

    code = ("import sys, warnings\nwarnings.simplefilter('always')\n"
            "from neurocoach.world import assets\n"
            "assert assets.fetch_slide_xml().is_file() and assets.jaco_arm_xml().is_file()\n"
            "print(sorted(m for m in ('gymnasium_robotics', 'dm_control') if m in sys.modules))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)
    assert done.stdout.strip() == "[]" and "AdroitHand" not in done.stderr
