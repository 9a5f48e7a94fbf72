"""The study's model classes in one table: build one from its settings, load a saved one.

:data:`MODEL_CLASSES` maps each algorithm class name of
:data:`~neurocoach.experiments.seed002.config.ALGORITHMS` (its ``"class"`` entry) to
the class that is trained and saved, as rl-zoo's ``ALGOS`` and
:data:`neurocoach.learn.deep_sb3.ALGORITHMS` do; :data:`_BUILDERS` maps it to the
function that turns the study's settings into that class's arguments.

Loading a saved model unpickles it (Stable-Baselines3's ``model.zip`` holds a
cloudpickle entry; ``SHOT``'s ``model.joblib`` is a joblib pickle): load only files of
your own runs, whose digests the run's checkpoint records
(:mod:`~neurocoach.experiments.seed002.train`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from sb3_contrib import TQC
from stable_baselines3 import PPO, SAC

from neurocoach._validate import InputError, check_option
from neurocoach.experiments.seed002.agents import BaselinesDDPG, her_kwargs
from neurocoach.experiments.seed002.demos import DemoDDPG
from neurocoach.experiments.seed002.shot import MODEL_FILE as SHOT_MODEL_FILE
from neurocoach.experiments.seed002.shot import ShotPolicy

__all__ = ["DEMO_CLASSES", "MODEL_CLASSES", "build_model", "load_model", "model_file"]

#: Algorithm class name -> the class trained, saved and loaded.
MODEL_CLASSES: dict[str, type] = {
    "PPO": PPO,
    "BaselinesDDPG": BaselinesDDPG,
    "DemoDDPG": DemoDDPG,
    "BC": DemoDDPG,  # a DemoDDPG that is only pre-trained (behaviour cloning)
    "SAC": SAC,
    "TQC": TQC,
    "SHOT": ShotPolicy,
}
#: Classes that learn from the physics oracle's demonstrations (both are ``DemoDDPG``).
DEMO_CLASSES = ("DemoDDPG", "BC")


def _ppo(s: dict[str, Any], off: dict[str, Any]) -> dict[str, Any]:
    lr0 = float(s["learning_rate"])
    lr = (lambda f: lr0 * f) if s.get("linear_lr_decay") else lr0
    return {"learning_rate": lr, "n_steps": int(s["n_steps"]),
            "batch_size": int(s["batch_size"]), "n_epochs": int(s["n_epochs"]),
            "gamma": float(s["gamma"]), "gae_lambda": float(s["gae_lambda"]),
            "clip_range": float(s["clip_range"]), "ent_coef": float(s["ent_coef"]),
            "policy_kwargs": {"net_arch": dict(s["net_arch"])}}


def _ddpg(s: dict[str, Any], off: dict[str, Any], demo: bool = False) -> dict[str, Any]:
    gamma = float(s["gamma"])
    extra = {"bc_weight": float(s["bc_weight"]),
             "demo_batch_size": int(s["demo_batch_size"])} if demo else {}
    return {"random_eps": float(s["random_eps"]), "noise_eps": float(s["noise_eps"]),
            "action_l2": float(s["action_l2"]),
            "clip_return": (1.0 / (1.0 - gamma)) if s["clip_return"] else None,
            "target_update": str(s["target_update"]),
            "policy_kwargs": {"net_arch": list(s["net_arch"])}, **extra, **off}


def _sac(s: dict[str, Any], off: dict[str, Any]) -> dict[str, Any]:
    return {"ent_coef": s["ent_coef"],
            "policy_kwargs": {"net_arch": list(s["net_arch"]),
                              "n_critics": int(s["n_critics"])}, **off}


def _tqc(s: dict[str, Any], off: dict[str, Any]) -> dict[str, Any]:
    return {"ent_coef": s["ent_coef"],
            "top_quantiles_to_drop_per_net": int(s["top_quantiles_to_drop_per_net"]),
            "policy_kwargs": {"net_arch": list(s["net_arch"]), "n_critics": int(s["n_critics"]),
                              "n_quantiles": int(s["n_quantiles"])}, **off}


#: Algorithm class name -> (settings, off-policy arguments) -> the class's arguments.
_BUILDERS: dict[str, Callable[[dict[str, Any], dict[str, Any]], dict[str, Any]]] = {
    "PPO": _ppo,
    "BaselinesDDPG": _ddpg,
    "DemoDDPG": lambda s, off: _ddpg(s, off, demo=True),
    "BC": _ddpg,
    "SAC": _sac,
    "TQC": _tqc,
}


def _off_policy(s: dict[str, Any], total_timesteps: int, her: bool) -> dict[str, Any]:
    """The replay and update arguments every off-policy class shares."""
    off = {"learning_rate": float(s["learning_rate"]),
           "buffer_size": int(min(s["buffer_size"], max(total_timesteps, 1000))),
           "batch_size": int(s["batch_size"]), "tau": float(s["tau"]),
           "gamma": float(s["gamma"]), "learning_starts": int(s["learning_starts"]),
           "train_freq": int(s["train_freq"]), "gradient_steps": int(s["gradient_steps"])}
    return off | her_kwargs(s) if her else off


def build_model(algo_class: str, settings: dict[str, Any], venv, seed: int,
                total_timesteps: int, her: bool, eeg: bool = False):
    """An untrained SB3 model of the study.

    Parameters
    ----------
    algo_class : {"PPO", "BaselinesDDPG", "DemoDDPG", "BC", "SAC", "TQC"}
        ``"BC"`` is a :class:`~neurocoach.experiments.seed002.demos.DemoDDPG` that is
        only ever pre-trained (behaviour cloning); its RL settings go unused.
    settings : dict
        Setting values (:func:`~neurocoach.experiments.seed002.config.algorithm_settings`).
    venv : VecEnv
        Training environments (wrapped in ``VecNormalize`` when ``settings["normalize"]``).
    seed : int
        Seed of the model (torch, action sampling).
    total_timesteps : int
        The run's budget (caps the replay buffer, which then never fills).
    her : bool
        Hindsight relabelling (``HerReplayBuffer``).
    eeg : bool
        The training rewards come from an EEG decoder: HER is refused.
    """
    check_option("algorithm class", algo_class, tuple(_BUILDERS))
    if her and eeg:
        raise InputError("EEG rewards need an agent without hindsight relabelling: "
                         "a relabelled goal was never shown to the observer.")
    cls = MODEL_CLASSES[algo_class]
    off = {} if cls is PPO else _off_policy(settings, total_timesteps, her)
    kwargs = _BUILDERS[algo_class](settings, off)
    if issubclass(cls, BaselinesDDPG):
        kwargs["explore_seed"] = int(seed) + 1
    return cls("MultiInputPolicy", venv, verbose=0, seed=int(seed), device="cpu", **kwargs)


def model_file(algo_class: str) -> str:
    """The saved model's file name in a run's checkpoint directory."""
    return SHOT_MODEL_FILE if algo_class == "SHOT" else "model.zip"


def load_model(algo_class: str, path: str | Path, venv):
    """Load a saved model of ``algo_class`` onto ``venv`` (a file of your own runs only:
    loading unpickles it)."""
    check_option("algorithm class", algo_class, tuple(MODEL_CLASSES))
    return MODEL_CLASSES[algo_class].load(path, env=venv, device="cpu")
