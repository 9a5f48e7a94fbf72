"""Sharing a trained seed 002 policy without pickle: its weights as ``.npz`` plus its config.

A run's checkpoint is pickle-based (``model.zip``, ``vecnormalize.pkl``) and safe to load
from your own runs only (:mod:`neurocoach.store.sealed`). :func:`export_policy` turns a
run of your own into one ``.npz`` file that holds only arrays: the policy network's
weights (``policy/<name>``, from ``state_dict``), the observation normaliser's
statistics (``vecnormalize/<key>/mean`` and ``/var``) and a JSON config (the algorithm
class, the policy's keyword arguments, the environment's keyword arguments, the
normaliser's settings). :func:`load_exported_policy` reads it with
``numpy.load(allow_pickle=False)`` and rebuilds the policy from the environment's spaces
and the config: nothing in the file is executed. The physics oracle's ``shot`` agent is
an extra-trees model, not a network, and has no such export.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch as th
from sb3_contrib import TQC
from stable_baselines3 import DDPG, PPO, SAC
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from neurocoach._validate import InputError, check_option
from neurocoach.experiments.seed002 import config as cfg
from neurocoach.experiments.seed002 import models
from neurocoach.experiments.seed002.runs import CHECKPOINT_DIR, read_checkpoint_state
from neurocoach.world.precision_ball.env import PrecisionBallEnv

__all__ = ["ExportedPolicy", "FORMAT", "export_policy", "load_exported_policy"]

#: The file format's name and version, stored in the config.
FORMAT = "neurocoach-policy/1"
#: Algorithm class -> the SB3 policy class its weights fill.
POLICY_CLASSES: dict[str, type] = {
    "PPO": PPO.policy_aliases["MultiInputPolicy"],
    "BaselinesDDPG": DDPG.policy_aliases["MultiInputPolicy"],
    "DemoDDPG": DDPG.policy_aliases["MultiInputPolicy"],
    "BC": DDPG.policy_aliases["MultiInputPolicy"],
    "SAC": SAC.policy_aliases["MultiInputPolicy"],
    "TQC": TQC.policy_aliases["MultiInputPolicy"],
}


def _run_spec(run_dir: Path) -> dict[str, Any]:
    """The run's spec from its ``result.json`` (JSON: safe to read from anyone)."""
    try:
        result = json.loads((run_dir / "result.json").read_text())
        return dict(result["spec"], run_id=result["run_id"])
    except (OSError, ValueError, KeyError, TypeError):
        raise InputError(f"{run_dir}: no finished run (a readable result.json with its "
                         "spec); export a run the study finished.") from None


def export_policy(run_dir: str | Path, path: str | Path) -> Path:
    """Write a finished run's policy as an ``.npz`` of arrays; refuses to overwrite.

    Parameters
    ----------
    run_dir : str or Path
        One run of a study of your own (``<study>/runs/<run id>``); its checkpoint's
        seal is checked before the model is loaded.
    path : str or Path
        The file to write (``.npz`` appended when missing).

    Returns
    -------
    Path
        The file written.
    """
    run_dir, path = Path(run_dir), Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    if path.exists():
        raise InputError(f"{path} already exists; it is never overwritten.")
    spec = _run_spec(run_dir)
    algo = check_option("algorithm", spec["algo"], cfg.ALGORITHM_NAMES)
    algo_class = cfg.ALGORITHMS[algo]["class"]
    if algo_class not in POLICY_CLASSES:
        raise InputError(f"algorithm {algo!r} ({algo_class}) is not a network; only "
                         f"{sorted(POLICY_CLASSES)} policies can be exported.")
    ckpt = run_dir / CHECKPOINT_DIR
    read_checkpoint_state(ckpt, spec["run_id"])  # the files are this user's run's own
    settings = cfg.algorithm_settings(algo)
    env_kwargs = cfg.env_kwargs(spec["stage"], spec["condition"], settings)
    venv = DummyVecEnv([lambda: PrecisionBallEnv(**env_kwargs)])
    normaliser = None
    if (ckpt / "vecnormalize.pkl").exists():
        normaliser = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), venv)
    model = models.load_model(algo_class, ckpt / models.model_file(algo_class),
                              normaliser or venv)
    arrays = {f"policy/{k}": v.detach().cpu().numpy()
              for k, v in model.policy.state_dict().items()}
    norm_config = None
    if normaliser is not None:
        keys = list(normaliser.norm_obs_keys or [])
        for key in keys:
            arrays[f"vecnormalize/{key}/mean"] = np.asarray(normaliser.obs_rms[key].mean)
            arrays[f"vecnormalize/{key}/var"] = np.asarray(normaliser.obs_rms[key].var)
        norm_config = {"keys": keys, "clip_obs": float(normaliser.clip_obs),
                       "epsilon": float(normaliser.epsilon)}
    config = {"format": FORMAT, "algo": algo, "algo_class": algo_class,
              "run_id": spec["run_id"], "env_kwargs": env_kwargs,
              "policy_kwargs": json.loads(json.dumps(model.policy_kwargs)),
              "normalizer": norm_config}
    arrays["config"] = np.array(json.dumps(config, sort_keys=True))
    venv.close()
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(buffer.getvalue())
        os.link(tmp, path)  # fails if path appeared meanwhile
    except FileExistsError:
        raise InputError(f"{path} already exists; it is never overwritten.") from None
    finally:
        os.unlink(tmp)
    return path


@dataclass
class ExportedPolicy:
    """A policy rebuilt from an exported file; ``predict`` as Stable-Baselines3's.

    Attributes
    ----------
    config : dict
        The file's config.
    policy : stable_baselines3.common.policies.BasePolicy
    normalizer : dict of str to (ndarray, ndarray), or None
        Per observation key: ``(mean, var)``.
    """

    config: dict[str, Any]
    policy: Any
    normalizer: dict[str, tuple[np.ndarray, np.ndarray]] | None

    def normalize(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """The observation as the training normaliser saw it (VecNormalize's formula)."""
        if not self.normalizer:
            return observation
        settings = self.config["normalizer"]
        out = dict(observation)
        for key, (mean, var) in self.normalizer.items():
            scaled = (np.asarray(observation[key]) - mean) / np.sqrt(var + settings["epsilon"])
            out[key] = np.clip(scaled, -settings["clip_obs"], settings["clip_obs"])
        return out

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """The action for a raw (unnormalised) observation, and ``state`` (unused)."""
        action, _ = self.policy.predict(self.normalize(observation), deterministic=deterministic)
        return action, state


def load_exported_policy(path: str | Path) -> ExportedPolicy:
    """Rebuild a policy from a file :func:`export_policy` wrote, running nothing in it.

    Raises
    ------
    InputError
        A file that is not such an export, or whose weights do not fit the policy.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        config = json.loads(str(arrays.pop("config")))
    except (OSError, ValueError, KeyError, zipfile.BadZipFile) as err:
        raise InputError(f"{path}: not an exported policy ({type(err).__name__}).") from None
    if not isinstance(config, dict) or config.get("format") != FORMAT:
        raise InputError(f"{path}: not an exported policy (format "
                         f"{config.get('format') if isinstance(config, dict) else None!r}, "
                         f"expected {FORMAT!r}).")
    algo_class = check_option("algo_class", config.get("algo_class"), tuple(POLICY_CLASSES))
    env = PrecisionBallEnv(**config["env_kwargs"])
    policy = POLICY_CLASSES[algo_class](env.observation_space, env.action_space,
                                         lambda _: 0.0, **config["policy_kwargs"])
    env.close()
    weights = {k.removeprefix("policy/"): th.as_tensor(v) for k, v in arrays.items()
               if k.startswith("policy/")}
    try:
        policy.load_state_dict(weights)
    except (RuntimeError, KeyError) as err:
        raise InputError(f"{path}: the weights do not fit a {algo_class} policy "
                         f"({str(err).splitlines()[0]}).") from None
    policy.set_training_mode(False)
    normalizer = None
    if config.get("normalizer"):
        normalizer = {k: (arrays[f"vecnormalize/{k}/mean"], arrays[f"vecnormalize/{k}/var"])
                      for k in config["normalizer"]["keys"]}
    return ExportedPolicy(config, policy, normalizer)
