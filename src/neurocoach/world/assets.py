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

import importlib.util
from pathlib import Path

import mujoco


def _package_dir(name: str) -> Path:
    """Where an installed package's files are, without importing it: importing
    gymnasium_robotics registers its envs and warns about AdroitHand every time, and
    dm_control is slow to import."""
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise ModuleNotFoundError(f"{name} is not installed; install neurocoach's "
                                  "dependencies (make install).")
    return Path(list(spec.submodule_search_locations)[0])


def fetch_assets_dir() -> Path:
    """Return the directory of the Fetch MJCF files inside gymnasium-robotics."""
    return _package_dir("gymnasium_robotics") / "envs" / "assets" / "fetch"


def fetch_slide_xml() -> Path:
    """Return the FetchSlide scene (seed 002 modified FetchSlide for bocce)."""
    return fetch_assets_dir() / "slide.xml"


def jaco_arm_xml() -> Path:
    """Return the Kinova Jaco arm MJCF shipped with dm_control."""
    return _package_dir("dm_control") / "third_party" / "kinova" / "jaco_arm.xml"


def load_model(path: Path) -> mujoco.MjModel:
    """Compile an MJCF file into a ``mujoco.MjModel``."""
    return mujoco.MjModel.from_xml_path(str(path))
