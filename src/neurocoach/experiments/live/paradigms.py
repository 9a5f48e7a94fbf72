"""The live paradigms by name: what :class:`~neurocoach.experiments.live.session.LiveSession` runs.

Each paradigm cuts its trials from the session's streams, calibrates, decides and
learns (:class:`~neurocoach.experiments.live.seed000.Seed000Live`,
:class:`~neurocoach.experiments.live.seed001.Seed001Live`); the session gives it the
buffer, the clock, the store and the outputs.
"""

from __future__ import annotations

from neurocoach.experiments.live.seed000 import Seed000Live
from neurocoach.experiments.live.seed001 import Seed001Live

__all__ = ["PARADIGM_CLASSES", "make_paradigm"]

#: Paradigm name -> its class.
PARADIGM_CLASSES = {"seed000": Seed000Live, "seed001": Seed001Live}


def make_paradigm(config, rng_seed: int, engine):
    """The paradigm ``config.paradigm`` names, attached to ``engine``."""
    if config.paradigm == "seed001":
        return Seed001Live(config, rng_seed, engine, learner=config.learner,
                           decoder=config.decoder)
    return PARADIGM_CLASSES[config.paradigm](config, rng_seed, engine)
