"""The runs ``tests/test_engine.py`` makes under each engine (and ``tests/ray_session.py``
under Ray): one definition, so both engines run the same thing."""

from __future__ import annotations

from neurocoach.experiments.seed002 import study as s2
from test_learn_cli import tiny_config

#: ``neurocoach experiment seed001`` options (the replay of both participants: two jobs).
SEED001_ARGS = ["--runs", "5", "--no-simulation", "--seed", "3"]


def seed002_config() -> s2.Seed002Config:
    """Three DDPG+HER runs (three seeds) of 200 steps at stage 1: three jobs, one more
    than the test cluster's two CPUs, so a stop after the first leaves one unstarted."""
    return s2.Seed002Config.preset("small", algorithms=["ddpg_her"], stages=[1], eeg=False,
                                   gif=False, total_timesteps=200, n_seeds=3,
                                   n_eval_episodes=1, n_final_episodes=2, anchor_episodes=2)


def compare_config():
    """The tiny learner comparison (two batches of runs); one local process."""
    return tiny_config(n_jobs=1)
