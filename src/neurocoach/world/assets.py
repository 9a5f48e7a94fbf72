"""Where the project's MuJoCo robot models come from: one decision for the whole project.

Facts found by trying on the target machine: gymnasium-robotics 1.4.2's Fetch
*environment classes* fail on mujoco >= 3.12 (an assertion in its joint helpers; fixed
upstream, not released), while dm_control 1.0.50 and later, which ship Kinova's Jaco arm
model, need mujoco >= 3.17. The two cannot both be used whole.

The decision: pin the newest mujoco with a dm_control that matches it, and install
gymnasium-robotics 1.4.2 for its *assets only*: the Fetch MJCF files and meshes in its
package data load fine in any mujoco, and our own environments drive them through the
``mujoco`` bindings instead of gymnasium-robotics' ``MujocoRobotEnv`` classes. Neither
model is copied into this repository; both are read from the installed packages.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import mujoco


def fetch_assets_dir() -> Path:
    """Return the directory of the Fetch MJCF files inside gymnasium-robotics."""
    return Path(str(resources.files("gymnasium_robotics") / "envs" / "assets" / "fetch"))


def fetch_slide_xml() -> Path:
    """Return the FetchSlide scene (seed 002 modified FetchSlide for bocce)."""
    return fetch_assets_dir() / "slide.xml"


def jaco_arm_xml() -> Path:
    """Return the Kinova Jaco arm MJCF shipped with dm_control."""
    return Path(str(resources.files("dm_control") / "third_party" / "kinova" / "jaco_arm.xml"))


def load_model(path: Path) -> mujoco.MjModel:
    """Compile an MJCF file into a ``mujoco.MjModel``."""
    return mujoco.MjModel.from_xml_path(str(path))
