"""Keyed random streams: one ``SeedSequence`` per run, a child stream per purpose.

Every random draw in neurocoach comes from :func:`keyed_generator` (or, where a library
wants a ``SeedSequence``, from :func:`keyed_seed_sequence`): the stream of a key
depends on the run's seed and the key alone, not on which other keys were drawn or in
which order. A resumed run, or one whose parts run in parallel, therefore draws exactly
what an uninterrupted serial run draws.
"""

from __future__ import annotations

import numpy as np

__all__ = ["keyed_generator", "keyed_seed_sequence"]


def keyed_seed_sequence(rng_seed: int, *key: int) -> np.random.SeedSequence:
    """The child ``SeedSequence`` of stream ``key`` of ``SeedSequence(rng_seed)``."""
    return np.random.SeedSequence(rng_seed, spawn_key=tuple(key))


def keyed_generator(rng_seed: int, *key: int) -> np.random.Generator:
    """The generator of child stream ``key`` of ``SeedSequence(rng_seed)``.

    Examples
    --------
    >>> a = keyed_generator(0, 3, 1).random()
    >>> _ = keyed_generator(0, 2).random()  # another stream drawn in between
    >>> a == keyed_generator(0, 3, 1).random()
    True
    """
    return np.random.default_rng(keyed_seed_sequence(rng_seed, *key))
