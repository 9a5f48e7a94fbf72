"""The robots: seed 000's Jaco arm (kinematics and MuJoCo throwing), imitation, the
throw library and the MuJoCo assets."""

from neurocoach.robot.jaco import Jaco

__all__ = ["Jaco"]
