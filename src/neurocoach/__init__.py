"""neurocoach: teach a robot arm a ball game from human brain signals, then let it coach.

The package joins three published systems (see the README): the EEG-taught ring-throw
coach (seed 000), robot reinforcement learning from error potentials (seed 001) and
precision ball sports by deep RL (seed 002). Every part runs on simulated people,
simulated EEG and simulated physics by default.
"""

__version__ = "0.1.0"
