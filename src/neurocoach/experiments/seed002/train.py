"""One training run of the seed 002 study: train, evaluate, checkpoint, resume.

A run is one algorithm on one stage and condition with one seed (and, for the EEG
study, one decoder). :func:`train_run` trains it in its own directory and writes
``result.json`` when it ends; a run directory that already holds ``result.json`` is
skipped, one that holds ``checkpoint/`` continues from it.

Evaluation (:class:`SuccessRecorder`): before training and then every ``eval_freq``
transitions the policy plays ``n_eval_episodes`` fresh test episodes without any
exploration (``predict(deterministic=True)``), seeded from the run's evaluation stream
(evaluation ``k`` plays seeds ``eval_base + k * n_eval_episodes + j``; the stream
depends on stage, condition and seed index only, so every algorithm meets the same
episodes). Training episodes' returns and successes are recorded as they end. After
training, ``n_final_episodes`` more test episodes (the final stream) give the run's
final test success. An episode succeeds when it terminates with the goal met (the
env's ``is_success`` on a terminal, not truncated, step).

Checkpoints (every ``checkpoint_freq`` transitions and at the end of training): the
model, the replay buffer (off-policy algorithms), the observation normaliser and the
recorder's state, written into ``checkpoint.tmp/`` and then renamed to
``checkpoint/``, so a run killed at any moment resumes from its last whole
checkpoint. A resumed run is not bit-identical to an uninterrupted one: torch's and the
environments' random states are not saved (the environments are reseeded with
``env seed + steps done``), the steps after the last checkpoint are trained again, and
the unfinished episode in the buffer is truncated (SB3's ``truncate_last_trajectory``).
The evaluation and final test streams do not depend on the interruption.
"""

from __future__ import annotations

import json
import logging
import os
import pickle
import shutil
import time
import zipfile
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import VecNormalize

from neurocoach._validate import InputError
from neurocoach.experiments.seed002 import agents, models
from neurocoach.experiments.seed002 import config as cfg
from neurocoach.experiments.seed002.curriculum import JackSpreadSchedule, jack_spread_at
from neurocoach.experiments.seed002.demos import attach_demonstrations
from neurocoach.experiments.seed002.runs import (
    CHECKPOINT_DIR,
    RESULT_FILE,
    STATE_FILE,
    RunSpec,
    evaluate_success,
    read_checkpoint_state,
    run_seeds,
    stream_seed,
)
from neurocoach.experiments.seed002.shot import train_shot_run
from neurocoach.store.run_dir import code_version, write_json_exclusive
from neurocoach.store.sealed import seal_files
from neurocoach.world.precision_ball.env import PrecisionBallEnv

logger = logging.getLogger(__name__)

__all__ = ["SuccessRecorder", "normalizer_epsilon", "train_run"]



def normalizer_epsilon(settings: dict[str, Any]) -> float:
    """SB3 ``VecNormalize``'s ``epsilon`` for a run's settings.

    Baselines' normaliser divides by ``max(std, norm_eps)``; ``VecNormalize`` divides by
    ``sqrt(var + epsilon)``, so ``epsilon = norm_eps**2`` floors the std the same way
    (within a factor of ``sqrt(2)`` where the two meet). Without ``norm_eps``: SB3's
    default (1e-8): a feature that barely varies, such as a resting ball's height
    (std 1e-4 m), is then blown up to the full clip range.
    """
    eps = settings.get("norm_eps")
    return 1e-8 if eps is None else float(eps) ** 2


class SuccessRecorder(BaseCallback):
    """Records training episodes, evaluates every ``eval_freq`` steps, checkpoints.

    Parameters
    ----------
    state : dict
        The recorder's state (``evals``, ``train_episodes``, counters); kept across a
        resume.
    eval_env : PrecisionBallEnv
    eval_base : int
        First seed of the evaluation stream.
    eval_freq, n_eval_episodes, checkpoint_freq : int
    save : callable
        ``save(model)`` writes a checkpoint.
    advance : callable
        ``advance(n)`` is told of ``n`` new transitions (progress bars).
    """

    def __init__(self, state: dict[str, Any], eval_env: PrecisionBallEnv, eval_base: int,
                 eval_freq: int, n_eval_episodes: int, checkpoint_freq: int,
                 save: Callable[[Any], None], advance: Callable[[int], None]) -> None:
        super().__init__(verbose=0)
        self.state = state
        self.eval_env = eval_env
        self.eval_base = int(eval_base)
        self.eval_freq = int(eval_freq)
        self.n_eval = int(n_eval_episodes)
        self.checkpoint_freq = int(checkpoint_freq)
        self._save = save
        self._advance = advance
        self._running: np.ndarray | None = None
        self._last_seen = 0

    def _vecnorm(self) -> VecNormalize | None:
        return self.model.get_vec_normalize_env()

    def evaluate_now(self) -> None:
        k = len(self.state["evals"])
        seeds = range(self.eval_base + k * self.n_eval, self.eval_base + (k + 1) * self.n_eval)
        succ, rets = evaluate_success(self.model, self._vecnorm(), self.eval_env, seeds)
        st = self.state
        recent = st["train_episodes"][st["train_mark"]:]
        st["train_mark"] = len(st["train_episodes"])
        st["evals"].append({
            "timesteps": int(self.num_timesteps), "episodes": len(st["train_episodes"]),
            "test_success": float(np.mean(succ)), "test_return": float(np.mean(rets)),
            "train_success": float(np.mean([e[2] for e in recent])) if recent else None,
            "train_return": float(np.mean([e[1] for e in recent])) if recent else None,
        })
        logger.info("eval %d at %d steps: test success %.2f", k, self.num_timesteps,
                    np.mean(succ))

    def _on_training_start(self) -> None:
        self._running = np.zeros(self.training_env.num_envs)
        self._last_seen = int(self.num_timesteps)
        if not self.state["evals"]:
            self.evaluate_now()

    def _on_step(self) -> bool:
        infos = self.locals["infos"]
        dones = self.locals["dones"]
        rewards = np.asarray(self.locals["rewards"], dtype=float)
        vn = self._vecnorm()
        if vn is not None:
            rewards = vn.get_original_reward()
        self._running += rewards
        for i, done in enumerate(dones):
            if done:
                info = infos[i]
                ok = bool(info.get("is_success", 0.0)) and not info.get("TimeLimit.truncated",
                                                                        False)
                self.state["train_episodes"].append(
                    [int(self.num_timesteps), float(self._running[i]), bool(ok)])
                self._running[i] = 0.0
        st = self.state
        self._advance(int(self.num_timesteps) - self._last_seen)
        self._last_seen = int(self.num_timesteps)
        if self.num_timesteps >= st["next_eval"]:
            self.evaluate_now()
            st["next_eval"] += self.eval_freq
        if self.num_timesteps >= st["next_checkpoint"]:
            st["next_checkpoint"] += self.checkpoint_freq
            self._save(self.model)
        return True


def _save_checkpoint(run_dir: Path, model, state: dict[str, Any], off_policy: bool,
                     run_id: str) -> None:
    tmp = run_dir / (CHECKPOINT_DIR + ".tmp")
    old = run_dir / (CHECKPOINT_DIR + ".old")
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    model.save(tmp / "model.zip")
    if off_policy:
        model.save_replay_buffer(tmp / "replay_buffer.pkl")
    vn = model.get_vec_normalize_env()
    if vn is not None:
        vn.save(str(tmp / "vecnormalize.pkl"))
    state = dict(state, timesteps=int(model.num_timesteps),
                 sealed=seal_files(tmp, run_id, exclude=(STATE_FILE,)))
    write_json_exclusive(tmp / STATE_FILE, state)
    cur = run_dir / CHECKPOINT_DIR
    if cur.exists():
        if old.exists():
            shutil.rmtree(old)
        os.replace(cur, old)
    os.replace(tmp, cur)
    if old.exists():
        shutil.rmtree(old)
    logger.info("checkpoint of %s at %d steps", run_dir.name, model.num_timesteps)


def _find_checkpoint(run_dir: Path) -> Path | None:
    for name in (CHECKPOINT_DIR, CHECKPOINT_DIR + ".old"):
        p = run_dir / name
        if (p / STATE_FILE).exists() and (p / "model.zip").exists():
            return p
    return None


def _capped(advance: Callable[[int], None], total: int) -> Callable[[int], None]:
    """``advance`` told of at most ``total`` transitions in all: SB3 finishes its last
    rollout past ``total_timesteps``, and a progress bar should end at its total."""
    told = [0]

    def capped(n: int) -> None:
        k = min(int(n), total - told[0])
        if k > 0:
            told[0] += k
            advance(k)

    return capped


def train_run(spec: RunSpec, run_dir: Path, *, algo_class: str, her: bool,
              settings: dict[str, Any], total_timesteps: int, rng_seed: int,
              eval_freq: int, n_eval_episodes: int, n_final_episodes: int,
              checkpoint_freq: int, subproc: bool = False,
              advance: Callable[[int], None] = lambda n: None) -> dict[str, Any]:
    """Train and evaluate one run; return (and write) its ``result.json``.

    Parameters
    ----------
    spec : RunSpec
    run_dir : Path
        The run's own directory (created if missing).
    algo_class, her, settings
        From :mod:`~neurocoach.experiments.seed002.config`.
    total_timesteps : int
        Transitions to train (all envs together). ``"BC"`` takes none: it is trained on
        its demonstrations alone (``pretrain_steps`` gradient steps); nor does
        ``"SHOT"`` (:func:`~neurocoach.experiments.seed002.shot.train_shot_run`).
    rng_seed : int
        The study's seed; the run's streams are children keyed by its id.
    eval_freq, n_eval_episodes, n_final_episodes, checkpoint_freq : int
    subproc : bool
        Environments in subprocesses.
    advance : callable
        Told of new transitions (progress); a skipped run reports all of its steps.

    Returns
    -------
    dict
        ``spec``, ``timesteps``, ``evals`` (the curve), ``train_episodes`` ([timesteps,
        return, success] each), ``final_test_success``, ``final_test_successes``,
        ``final_test_return``, ``wall_s`` (up to the last checkpoint before an
        interruption plus the time after it), ``resumed_from``.
    """
    run_dir = Path(run_dir)
    advance = _capped(advance, int(total_timesteps))
    done = run_dir / RESULT_FILE
    if done.exists():
        advance(total_timesteps)
        return json.loads(done.read_text())
    if algo_class == "SHOT":  # no environment step: plan, fit, evaluate
        result = train_shot_run(spec, run_dir, settings, rng_seed, n_eval_episodes,
                                n_final_episodes,
                                n_workers=int(settings["n_envs"]) if subproc else 1)
        advance(total_timesteps)
        return result
    run_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    streams = run_seeds(rng_seed, spec)
    model_seed, env_seed = streams["model"], streams["env"]
    eval_base, final_base = streams["eval_base"], streams["final_base"]
    eeg = None
    eeg_seq = None
    if spec.eeg_model is not None:
        rate = 1.0 - float(spec.eeg_accuracy)
        eeg = {"false_alarm": rate, "miss": rate, "reward_model": spec.eeg_model}
        eeg_seq = stream_seed(rng_seed, "eeg|" + spec.run_id)
    n_envs = int(settings["n_envs"])
    off_policy = algo_class != "PPO"
    ckpt = _find_checkpoint(run_dir)
    resumed_from = None
    if ckpt is not None:
        state = read_checkpoint_state(ckpt, spec.run_id)  # refuses files it did not seal
        resumed_from = int(state["timesteps"])
        env_seed += resumed_from  # fresh episodes after the resume
    train_options = cfg.train_env_options(settings)
    widen = settings.get("jack_spread_widen")
    if widen is not None:  # the curriculum's spread where the run stands
        train_options["jack_spread"] = jack_spread_at(resumed_from or 0, total_timesteps, widen)
    venv = agents.make_vec_env(spec.stage, spec.condition, n_envs, env_seed, eeg=eeg,
                               eeg_seed=eeg_seq, subproc=subproc, env_options=train_options)
    if ckpt is not None:
        try:  # sealed, so this user's own files; still, a truncated one is one line
            if settings.get("normalize"):
                venv = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), venv)
            model = models.load_model(algo_class, ckpt / "model.zip", venv)
            if off_policy and (ckpt / "replay_buffer.pkl").exists():
                model.load_replay_buffer(ckpt / "replay_buffer.pkl")
        except (zipfile.BadZipFile, EOFError, OSError, KeyError, ValueError, AssertionError,
                pickle.UnpicklingError) as err:
            venv.close()
            raise InputError(f"{ckpt}: the checkpoint cannot be loaded ({type(err).__name__}: "
                             f"{str(err)[:80]}); delete {ckpt} to train {spec.run_id} "
                             "again from its start.") from None
        logger.info("%s resumes at %d steps", spec.run_id, model.num_timesteps)
        advance(int(model.num_timesteps))
    else:
        if settings.get("normalize"):
            venv = VecNormalize(venv, norm_obs=True, norm_reward=False,
                                clip_obs=float(settings["clip_obs"]),
                                gamma=float(settings["gamma"]),
                                epsilon=normalizer_epsilon(settings))
        model = models.build_model(algo_class, settings, venv, model_seed, total_timesteps,
                                   her=her, eeg=eeg is not None)
        state = {"evals": [], "train_episodes": [], "train_mark": 0,
                 "next_eval": eval_freq, "next_checkpoint": checkpoint_freq}
    # the code of every start and resume of the run (a run may span versions)
    state["code"] = [*state.get("code", []), code_version()]
    if algo_class in models.DEMO_CLASSES:  # demonstrations are replanned, never checkpointed
        state["demonstrations"] = attach_demonstrations(
            model, spec.stage, spec.condition, int(settings["demo_episodes"]),
            streams["demo"],
            update_normalizer=ckpt is None,
            relabel=bool(settings.get("demo_relabel", True)),
            n_workers=n_envs if subproc else 1)
        if ckpt is None and int(settings.get("pretrain_steps", 0)) > 0:
            t = time.perf_counter()  # a resumed model was saved after its pretraining
            fit = model.pretrain(int(settings["pretrain_steps"]),
                                 critic=algo_class != "BC",  # BC never uses its critic
                                 lr_decay=bool(settings.get("pretrain_lr_decay", False)))
            state["pretrain"] = dict(fit, wall_s=time.perf_counter() - t)
    eval_env = PrecisionBallEnv(**cfg.env_kwargs(spec.stage, spec.condition))
    prior_wall = float(state.get("wall_s", 0.0))  # time spent before an interruption

    def save(m, with_buffer: bool = off_policy) -> None:
        state["wall_s"] = prior_wall + time.perf_counter() - start
        _save_checkpoint(run_dir, m, state, with_buffer, spec.run_id)

    recorder = SuccessRecorder(state, eval_env, eval_base, eval_freq, n_eval_episodes,
                               checkpoint_freq, save=save, advance=advance)
    model.set_logger(Logger(None, []))  # SB3's default makes a /tmp/SB3-* dir per run
    # BC learns from the demonstrations alone (its pretraining): no environment step
    remaining = 0 if algo_class == "BC" else int(total_timesteps) - int(model.num_timesteps)
    if remaining > 0:
        callback = recorder if widen is None else CallbackList(
            [JackSpreadSchedule(total_timesteps, widen), recorder])
        model.learn(total_timesteps=remaining, callback=callback,
                    reset_num_timesteps=ckpt is None)
    else:
        recorder.init_callback(model)  # what learn would have done, for the evaluation
        advance(max(0, int(total_timesteps) - int(model.num_timesteps)))
    if not state["evals"] or state["evals"][-1]["timesteps"] < model.num_timesteps:
        recorder.evaluate_now()
    save(model, with_buffer=False)  # the final model (the buffer is no longer needed)
    seeds = range(final_base, final_base + int(n_final_episodes))
    succ, rets = evaluate_success(model, model.get_vec_normalize_env(), eval_env, seeds)
    venv.close()
    eval_env.close()
    result = {
        "spec": asdict(spec), "run_id": spec.run_id, "timesteps": int(model.num_timesteps),
        "evals": state["evals"], "train_episodes": state["train_episodes"],
        "final_test_success": float(np.mean(succ)), "final_test_successes": succ,
        "final_test_return": float(np.mean(rets)), "n_final_episodes": int(n_final_episodes),
        "wall_s": prior_wall + time.perf_counter() - start, "resumed_from": resumed_from,
        "demonstrations": state.get("demonstrations"), "pretrain": state.get("pretrain"),
        "seeds": {"model": model_seed, "env": env_seed, "eval_base": eval_base,
                  "final_base": final_base},
        "code": state["code"],  # each start's and resume's code
    }
    write_json_exclusive(done, result)
    return result
