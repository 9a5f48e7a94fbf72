"""What one run of the seed 002 study is: its spec, its random streams, its files, its tests.

A run is one algorithm on one stage and condition with one seed (and, for the EEG
study, one decoder): :class:`RunSpec`. Its integer seeds come from named child streams
of the study's seed (:func:`run_seeds`), so every algorithm of a stage, condition and
seed meets the same evaluation episodes, whatever order the runs go in.
:func:`evaluate_success` plays those test episodes. The run's directory holds
:data:`RESULT_FILE` when it is done and :data:`CHECKPOINT_DIR` while it trains.
"""

from __future__ import annotations

import json
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from neurocoach._validate import InputError
from neurocoach.store.sealed import check_sealed

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecNormalize

    from neurocoach.world.precision_ball.env import PrecisionBallEnv

__all__ = ["CHECKPOINT_DIR", "RESULT_FILE", "STATE_FILE", "RunSpec", "evaluate_success",
           "read_checkpoint_state", "run_seeds", "stream_seed"]

#: A finished run's results, in its directory.
RESULT_FILE = "result.json"
#: A run's last whole checkpoint (written as ``checkpoint.tmp/``, then renamed).
CHECKPOINT_DIR = "checkpoint"
#: The checkpoint's own record: its step count, the recorder's state and the seal of
#: its files (:func:`neurocoach.store.sealed.seal_files`).
STATE_FILE = "state.json"


@dataclass(frozen=True)
class RunSpec:
    """One run of the study.

    Attributes
    ----------
    algo : str
        A name of :data:`~neurocoach.experiments.seed002.config.ALGORITHMS`.
    stage : int
    condition : str
        ``"ball:friction"``.
    seed_index : int
    eeg_model : str or None
        ``"raw"`` or ``"surrogate"`` for EEG rewards; None for the env's reward.
    eeg_accuracy : float or None
        Balanced accuracy of the decoder (symmetric rates ``1 - accuracy``).
    """

    algo: str
    stage: int
    condition: str
    seed_index: int
    eeg_model: str | None = None
    eeg_accuracy: float | None = None

    @property
    def run_id(self) -> str:
        """A file-safe name: ``ddpg_her-s3-bocce_0.4-seed0`` (+ ``-eeg_raw_0.80``)."""
        cond = self.condition.replace(":", "_")
        eeg = "" if self.eeg_model is None else f"-eeg_{self.eeg_model}_{self.eeg_accuracy:.2f}"
        return f"{self.algo}-s{self.stage}-{cond}{eeg}-seed{self.seed_index}"

    @property
    def learner_key(self) -> str:
        """Key of the model, env and demo streams: the run without its reward model.

        An EEG run draws the networks, episodes and demonstrations that the same run on
        the env's reward draws (common random numbers), so the two differ by the
        rewards alone: at accuracy 1.0 with the raw reward they train alike. (Before
        2026-12-24 these streams were keyed by :attr:`run_id`, so an EEG run was also
        another seed.)
        """
        cond = self.condition.replace(":", "_")
        return f"{self.algo}-s{self.stage}-{cond}-seed{self.seed_index}"

    @property
    def eval_key(self) -> str:
        """Key of the evaluation streams: shared by all algorithms of a stage/condition/seed."""
        return f"s{self.stage}|{self.condition}|seed{self.seed_index}"


def stream_seed(rng_seed: int, key: str) -> np.random.SeedSequence:
    """The run's child ``SeedSequence`` for a named stream (independent of run order)."""
    return np.random.SeedSequence(int(rng_seed), spawn_key=(zlib.crc32(key.encode()),))


def _int_seed(seq: np.random.SeedSequence) -> int:
    return int(seq.generate_state(1, dtype=np.uint32)[0] // 4)  # room for + offsets


def run_seeds(rng_seed: int, spec: RunSpec) -> dict[str, int]:
    """A run's integer seeds: ``model``, ``env`` and ``demo`` of its learner (shared with
    its twin on another reward, :attr:`RunSpec.learner_key`), ``eval_base`` and
    ``final_base`` shared by every algorithm of its stage, condition and seed."""
    own = {k: _int_seed(stream_seed(rng_seed, f"{k}|" + spec.learner_key))
           for k in ("model", "env", "demo")}
    return {**own, **{f"{k}_base": _int_seed(stream_seed(rng_seed, f"{k}|" + spec.eval_key))
                      for k in ("eval", "final")}}


def evaluate_success(model, vecnorm: VecNormalize | None, env: PrecisionBallEnv,
                     seeds) -> tuple[list[bool], list[float]]:
    """Play one test episode per seed without exploration; successes and returns.

    Parameters
    ----------
    model : stable_baselines3 model, or anything with its ``predict``
    vecnorm : VecNormalize or None
        The training normaliser (its statistics normalise the observations).
    env : PrecisionBallEnv
        Test environment (the env's own reward: never an EEG wrapper).
    seeds : iterable of int
        ``reset(seed=...)`` of each episode.
    """
    successes, returns = [], []
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        total, state, first = 0.0, None, True
        while True:
            o = vecnorm.normalize_obs(obs) if vecnorm is not None else obs
            # state and episode_start carry a plan over the episode (ShotPolicy, SB3's
            # recurrent policies); the other SB3 policies ignore them
            action, state = model.predict(o, state=state, episode_start=np.array([first]),
                                          deterministic=True)
            first = False
            obs, reward, term, trunc, info = env.step(np.clip(action, -1.0, 1.0))
            total += float(reward)
            if term or trunc:
                break
        successes.append(bool(info["is_success"]) and bool(term))
        returns.append(total)
    return successes, returns


def read_checkpoint_state(checkpoint: str | Path, run_id: str) -> dict:
    """A checkpoint's state, once every file in it is the one its run sealed.

    Call it before loading anything from the checkpoint: its model, replay buffer and
    normaliser are pickle-based (:mod:`neurocoach.store.sealed`).

    Raises
    ------
    InputError
        A state file that is not a JSON object with ``timesteps``, or a checkpoint whose
        files are not the ones this user's run of ``run_id`` sealed.
    """
    checkpoint = Path(checkpoint)
    try:
        state = json.loads((checkpoint / STATE_FILE).read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"{checkpoint / STATE_FILE}: not a readable checkpoint state "
                         f"({type(err).__name__}); delete the checkpoint to train the run "
                         "again.") from None
    if not isinstance(state, dict) or not isinstance(state.get("timesteps"), int):
        raise InputError(f"{checkpoint / STATE_FILE}: not a checkpoint state (no "
                         "'timesteps'); delete the checkpoint to train the run again.")
    check_sealed(checkpoint, state.get("sealed"), run_id, exclude=(STATE_FILE,))
    return state
