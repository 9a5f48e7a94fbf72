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
