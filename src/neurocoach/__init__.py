"""neurocoach: teach a robot arm a ball game from human brain signals, then let it coach.

The package joins three published systems (see the README): the EEG-taught ring-throw
coach (seed 000), robot reinforcement learning from error potentials (seed 001) and
precision ball sports by deep RL (seed 002). Every part runs on simulated people,
simulated EEG and simulated physics by default.
"""

__version__ = "0.1.0"

# The Gymnasium ids (neurocoach/Baskets-v0, PrecisionBall-v0...) register here, as
# gymnasium_robotics's do on its import: by entry-point strings, so no environment
# module is imported until gymnasium.make asks for it.
from neurocoach.world import register_envs as _register_envs  # noqa: E402

_register_envs()
