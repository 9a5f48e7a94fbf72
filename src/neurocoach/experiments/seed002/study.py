"""Seed 002's study: PPO, DDPG and DDPG+HER (and ours) on PrecisionBall.

Ours: SAC+HER and TQC+HER with rl-baselines3-zoo's Fetch settings, DDPG+HER that
also learns from the physics oracle's demonstrations (``ddpg_her_demo``,
:mod:`neurocoach.experiments.seed002.demos`: imitation plus RL, not RL from scratch),
and behaviour cloning of those demonstrations alone (``bc``: no reward, no environment
step, so ``--steps`` does not apply to it; its one evaluation before the final test is
at 0 steps).

What is trained (:func:`plan_runs`)
-----------------------------------
* **Stages** (the seed's Figs. 3-5): every algorithm on stages 1-3 of the seed's default
  scene (``default:0.1``: red/blue 920 g, 0.11 m; jack 275 g; wood, friction 0.1).
* **Table I**: DDPG+HER at stage 3 on two ball sets x four frictions (``boccia`` 275 g
  and ``bocce`` 920 g; 0.1, 0.4, 0.7, 1.0).
* **EEG rewards**: PPO, an agent without HER (see :mod:`neurocoach.bci.eeg_reward`
  for why), at stage 1, trained on a simulated decoder's outcomes at several balanced
  accuracies, with the raw decoded reward and with the unbiased surrogate; tested on
  the true outcome.

Each run has ``n_seeds`` seeds, numbered from ``first_seed`` (0): a study of seeds 1 and
2 alone trains them as a three-seed study does, their random streams being named by
their number (:func:`~neurocoach.experiments.seed002.runs.run_seeds`). Every setting,
and where it came from, is in :mod:`neurocoach.experiments.seed002.config`; sizes:
``paper`` (250k steps per run, 3 seeds, the whole plan: a benchmark, hours to days on
CPU) and ``small`` (2000 steps, 1 seed, stages 1 and 3, Table I on ``boccia:0.4`` and
``bocce:0.4``, EEG at accuracies 1.0, 0.8 and 0.6, 5-episode evaluations every 1000
steps, 10 final test episodes, 5 anchor episodes; SAC/TQC nets of 2 x 64 at batch 256,
PPO rollouts of 256, 10 demonstrations instead of 1000 (``bc``: 4000) and 500 cloning
steps instead of 60k: minutes on 2 cores). A subset is named with ``algorithms``,
``stages`` and ``conditions``.

Measured here (2 shared cores, ``nice``, one torch thread): ``small`` took 865 s with
the machine's load at 5-9; one paper-size DDPG+HER run (250k steps, 50 evaluations of
20 episodes, 100 final episodes, checkpoints every 25k) took 72 min. SAC+HER and
TQC+HER with the zoo's 3 x 512 critics at batch 2048 make about 1.3 gradient steps a
second on one CPU core, so their 250k-step paper runs (one update per step) need
about two days each on CPU: run them on a GPU machine.

Converged (:func:`convergence`)
-------------------------------
The seed reports "mean and max success rates ... only for timesteps after the model's
convergence" without defining convergence. Ours: the test-success curve (one value per
evaluation) is smoothed by a trailing moving average over ``window`` evaluations (5;
fewer at the start); its final level is the last smoothed value; the run has converged
at the first evaluation after which the smoothed curve stays within ``tolerance``
(0.05) of that final level. ``episodes_to_converge`` counts training episodes (all
environments) up to that evaluation; ``test_success_max`` and
``test_success_mean_after_convergence`` are the max and mean of the raw curve from
there on, the max taken with the final test too (the run's last evaluation, on
``n_final_episodes`` episodes: a curve of 10-episode evaluations could otherwise print
a max below the final mean).

Results rows (``seed002.json`` ``results``)
-------------------------------------------
One per algorithm, stage and condition (and EEG decoder): ``test_success_mean`` (mean
over seeds x ``n_final_episodes`` final test episodes: 100 at paper, 10 at small),
``test_success_max`` (max over seeds of the curve's max after convergence),
``test_success_mean_after_convergence`` (mean over seeds; the seed's Table I "mean"),
``episodes_to_converge`` (mean over seeds), ``timesteps`` (per run), ``seeds``,
``code_versions`` (the code its runs were trained with: ``<version>+<commit>``, a study
resumed across versions may mix them) and ``per_seed`` (each with its run's ``code``);
``oracle_success_same_episodes``, the physics oracle replayed on the
row's own final test episodes (``oracle_final_episodes``), and ``fraction_of_oracle``,
the row's mean over it: a paired ratio, where the ``anchors`` are measured on other
starts. ``curves`` holds every run's train and test success per evaluation;
each run's directory (``runs/<run id>/result.json``) also holds every training
episode's return.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import time
from collections.abc import Callable
from contextlib import closing
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from neurocoach._validate import InputError, check_int, check_option, stored_config
from neurocoach.engine import Engine, LocalEngine
from neurocoach.experiments.seed002 import config as cfg
from neurocoach.experiments.seed002.agents import in_subprocesses
from neurocoach.experiments.seed002.config import env_kwargs, parse_condition
from neurocoach.experiments.seed002.gif import write_gif
from neurocoach.experiments.seed002.reported import SEED002_REPORTED
from neurocoach.experiments.seed002.runs import RunSpec
from neurocoach.experiments.seed002.train import train_run
from neurocoach.report import seed002_figures
from neurocoach.store.run_dir import check_resumable, versions, write_json_exclusive
from neurocoach.world.precision_ball.env import PrecisionBallEnv
from neurocoach.world.precision_ball.oracle import PhysicsOracle, measure_anchors

logger = logging.getLogger(__name__)

__all__ = ["KIND", "PLAN_FILENAME", "RESULTS_FILENAME", "SIZES", "Seed002Config",
           "add_paired_oracle", "convergence", "cpus_per_run", "oracle_on_final_episodes",
           "plan_runs", "run", "summarize"]

KIND = "seed002"
RESULTS_FILENAME = "seed002.json"
PLAN_FILENAME = "seed002_plan.json"
SIZES = ("small", "paper", "seed-scale")
DEFAULT_CONDITION = cfg.STUDY["default_condition"][0]
_SMALL = cfg.SIZES["small"]


@dataclass(frozen=True)
class Seed002Config:
    """Every parameter of a study run (``config`` in ``seed002.json``).

    Attributes
    ----------
    size : {"small", "paper", "seed-scale"}
        ``seed-scale``: the seed's own data budget (12 workers x 2 rollouts x 80 epochs,
        7.68 M steps a run, 24 environments; DDPG+HER at stage 3 and Table I).
    algorithms : list of str
        Names of :data:`~neurocoach.experiments.seed002.config.ALGORITHMS`.
    stages : list of int
    conditions : list of str or None
        ``"ball:friction"``; None: the default plan (stages on ``default:0.1``, Table I
        on its conditions). Given: every algorithm x stage x condition.
    n_seeds, total_timesteps, eval_freq, n_eval_episodes, n_final_episodes,
    checkpoint_freq, anchor_episodes : int
    first_seed : int
        The first seed's number: the runs train seeds ``first_seed`` to
        ``first_seed + n_seeds - 1``.
    table_conditions : list of str
    eeg : bool
        Train the EEG-reward runs.
    eeg_algorithm : str
    eeg_stage : int
    eeg_accuracies : list of float
    eeg_models : list of str
    subproc : bool
        Environments in subprocesses (``SubprocVecEnv``).
    n_envs : int or None
        Environments per run, replacing each algorithm's own, with the batch scaled as
        the seed's MPI workers did
        (:func:`~neurocoach.experiments.seed002.config.scaled_to_envs`); None: each
        algorithm's own (2).
    torch_threads : int
        ``torch.set_num_threads`` during the study.
    gif : bool
        Render a GIF of a trained policy.
    """

    size: str = "small"
    algorithms: tuple[str, ...] = tuple(cfg.ALGORITHM_NAMES)
    stages: tuple[int, ...] = (1, 3)
    conditions: tuple[str, ...] | None = None
    n_seeds: int = 1
    first_seed: int = 0
    total_timesteps: int = _SMALL["total_timesteps"]
    eval_freq: int = 1_000
    n_eval_episodes: int = 5
    n_final_episodes: int = 10
    checkpoint_freq: int = 1_000
    anchor_episodes: int = 5
    table_conditions: tuple[str, ...] = ()
    eeg: bool = True
    eeg_algorithm: str = "ppo"
    eeg_stage: int = 1
    eeg_accuracies: tuple[float, ...] = tuple(_SMALL["eeg_accuracies"])
    eeg_models: tuple[str, ...] = ("raw", "surrogate")
    subproc: bool = False
    n_envs: int | None = None
    torch_threads: int = 1
    gif: bool = True

    def __post_init__(self) -> None:
        for name in ("algorithms", "stages", "table_conditions", "eeg_accuracies",
                     "eeg_models"):  # lists from JSON or a caller: stored as tuples
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if self.conditions is not None:
            object.__setattr__(self, "conditions", tuple(self.conditions))
        self.validate()

    @classmethod
    def preset(cls, size: str, **overrides: Any) -> Seed002Config:
        """The ``small``, ``paper`` or ``seed-scale`` study; ``overrides`` (not None)
        replace fields."""
        check_option("size", size, SIZES)
        return cls(**{**PRESETS[size], "size": size,
                      **{k: v for k, v in overrides.items() if v is not None}})

    def validate(self) -> None:
        """Raise :class:`InputError` for any bad field."""
        check_option("size", self.size, SIZES)
        if not self.algorithms:
            raise InputError("algorithms must name at least one algorithm; got none.",
                             parameter="algorithms")
        for a in self.algorithms:
            check_option("algorithms", a, cfg.ALGORITHM_NAMES)
        if not self.stages:
            raise InputError("stages must name at least one stage; got none.",
                             parameter="stages")
        for s in self.stages:
            check_int("stages", s, min_value=1, max_value=3)
        for a in self.algorithms:
            allowed = cfg.ALGORITHMS[a].get("stages", (1, 2, 3))
            bad = sorted(set(self.stages) - set(allowed))
            if bad:
                raise InputError(f"algorithms {a} runs at stages {list(allowed)} only; got "
                                 f"stage {bad[0]}. Leave that stage out, or run {a} in a "
                                 "study of its own.", parameter="algorithms")
        for c in list(self.conditions or ()) + list(self.table_conditions):
            parse_condition(c)
        check_int("n_seeds", self.n_seeds, min_value=1, max_value=100)
        check_int("first_seed", self.first_seed, min_value=0, max_value=99)
        check_int("total_timesteps", self.total_timesteps, min_value=200,
                  max_value=100_000_000)
        check_int("eval_freq", self.eval_freq, min_value=1)
        check_int("n_eval_episodes", self.n_eval_episodes, min_value=1)
        check_int("n_final_episodes", self.n_final_episodes, min_value=1)
        check_int("checkpoint_freq", self.checkpoint_freq, min_value=1)
        check_int("anchor_episodes", self.anchor_episodes, min_value=0)
        check_int("torch_threads", self.torch_threads, min_value=1, max_value=256)
        if self.n_envs is not None:
            check_int("n_envs", self.n_envs, min_value=1, max_value=256)
        check_option("eeg_algorithm", self.eeg_algorithm, cfg.EEG_ALGORITHMS)
        for m in self.eeg_models:
            check_option("eeg_models", m, ("raw", "surrogate"))
        for acc in self.eeg_accuracies:
            if not (0.5 < float(acc) <= 1.0):
                raise InputError(f"eeg_accuracies must lie in (0.5, 1]; got {acc!r}.",
                                 parameter="eeg_accuracies")

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


PRESETS: dict[str, dict[str, Any]] = {
    size: {"algorithms": tuple(p["algorithms"]), "stages": tuple(p["stages"]),
           "n_seeds": p["n_seeds"], "total_timesteps": p["total_timesteps"],
           "eval_freq": p["eval_freq"], "n_eval_episodes": p["n_eval_episodes"],
           "n_final_episodes": p["n_final_episodes"], "checkpoint_freq": p["checkpoint_freq"],
           "anchor_episodes": p["anchor_episodes"],
           "table_conditions": tuple(p["table_conditions"]),
           "eeg_algorithm": p["eeg_algorithm"], "eeg_stage": p["eeg_stage"],
           "eeg_accuracies": tuple(p["eeg_accuracies"]), "eeg_models": tuple(p["eeg_models"]),
           "subproc": size != "small", "n_envs": p.get("n_envs"), "eeg": p.get("eeg", True)}
    for size, p in cfg.SIZES.items()
}
"""The study's sizes (from :data:`~neurocoach.experiments.seed002.config.SIZES`)."""


def plan_runs(config: Seed002Config) -> list[RunSpec]:
    """The study's runs, in order (stages, Table I, EEG), without duplicates."""
    specs: list[RunSpec] = []
    seeds = range(config.first_seed, config.first_seed + config.n_seeds)
    if config.conditions is not None:
        for a in config.algorithms:
            for st in config.stages:
                for c in config.conditions:
                    specs += [RunSpec(a, st, c, k) for k in seeds]
    else:
        for a in config.algorithms:
            for st in config.stages:
                specs += [RunSpec(a, st, DEFAULT_CONDITION, k) for k in seeds]
        table_algo = cfg.STUDY["table_algorithm"][0]
        table_stage = cfg.STUDY["table_stage"][0]
        if table_algo in config.algorithms and table_stage in config.stages:
            for c in config.table_conditions:
                specs += [RunSpec(table_algo, table_stage, c, k) for k in seeds]
    eeg_ok = config.conditions is None or DEFAULT_CONDITION in config.conditions
    if (config.eeg and eeg_ok and config.eeg_algorithm in config.algorithms
            and config.eeg_stage in config.stages):
        for acc in config.eeg_accuracies:
            for m in config.eeg_models:
                if m == "surrogate" and float(acc) == 1.0:
                    continue  # a perfect channel: the surrogate is the raw reward
                specs += [RunSpec(config.eeg_algorithm, config.eeg_stage, DEFAULT_CONDITION,
                                  k, eeg_model=m, eeg_accuracy=float(acc)) for k in seeds]
    unique: dict[str, RunSpec] = {}
    for s in specs:
        unique.setdefault(s.run_id, s)
    return list(unique.values())


def cpus_per_run(config: Seed002Config, specs: list[RunSpec]) -> int:
    """The cores a run of ``specs`` asks of an engine: one for each of its environments
    where they run in subprocesses (each takes a core), else one; the largest over
    ``specs``, whose algorithms may differ in their own number of environments."""
    def cores(spec: RunSpec) -> int:
        n_envs = int(cfg.algorithm_settings(spec.algo, config.size, config.n_envs)["n_envs"])
        return n_envs if in_subprocesses(n_envs, config.subproc) else 1
    return max([cores(s) for s in specs] or [1])


def convergence(curve, window: int = 5, tolerance: float = 0.05) -> dict[str, Any]:
    """Where a test-success curve converges (module docstring) and what follows.

    Parameters
    ----------
    curve : array-like of float, shape (n_evals,)
        Test success per evaluation, in [0, 1].
    window : int
        Trailing moving-average length (evaluations).
    tolerance : float
        Allowed distance of the smoothed curve from its final level.

    Returns
    -------
    dict
        ``index`` (first converged evaluation), ``final_level``, ``max_after``,
        ``mean_after``.
    """
    y = np.asarray(curve, dtype=float)
    if y.ndim != 1 or y.size == 0 or not np.all(np.isfinite(y)):
        raise InputError(f"curve must be a non-empty 1-D finite array; got shape {y.shape}.")
    window = check_int("window", window, min_value=1)
    c = np.concatenate([[0.0], np.cumsum(y)])
    idx = np.arange(y.size)
    lo = np.maximum(0, idx - window + 1)
    smooth = (c[idx + 1] - c[lo]) / (idx + 1 - lo)
    final = smooth[-1]
    outside = np.abs(smooth - final) > tolerance + 1e-12
    last_out = np.flatnonzero(outside)
    index = int(last_out[-1] + 1) if last_out.size else 0
    after = y[index:]
    return {"index": index, "final_level": float(final), "max_after": float(after.max()),
            "mean_after": float(after.mean())}


def _run_summary(result: dict[str, Any], window: int, tol: float) -> dict[str, Any]:
    evals = result["evals"]
    conv = convergence([e["test_success"] for e in evals], window, tol)
    return {"seed_index": result["spec"]["seed_index"], "run_id": result["run_id"],
            "final_test_success": result["final_test_success"],
            "converged_eval": conv["index"],
            "episodes_to_converge": evals[conv["index"]]["episodes"],
            "timesteps_to_converge": evals[conv["index"]]["timesteps"],
            # the final test is the run's last evaluation: a max below it is no max
            "test_success_max": max(conv["max_after"], float(result["final_test_success"])),
            "test_success_mean_after_convergence": conv["mean_after"],
            "final_level": conv["final_level"], "timesteps": result["timesteps"],
            "demonstration_transitions": int((result.get("demonstrations") or {})
                                             .get("transitions", 0)),
            "train_episodes": len(result["train_episodes"]), "wall_s": result["wall_s"],
            # the code of each start and resume of the run (None: from before it was recorded)
            "code": result.get("code")}


def _code_labels(code: list[dict[str, Any]] | dict[str, Any] | None) -> list[str]:
    """A run's code as labels, one per start and resume: ``0.1.0+<commit>`` (``-dirty``
    with uncommitted changes), the version alone outside a checkout, ``not recorded`` for
    a run (or the part of one) from before the code was recorded."""
    if not code:
        return ["not recorded"]
    labels = []
    for c in code if isinstance(code, list) else [code]:
        label = str(c.get("neurocoach"))
        if c.get("git_commit"):
            label += f"+{c['git_commit'][:12]}" + ("-dirty" if c.get("git_dirty") else "")
        labels.append(label)
    return labels


def summarize(results: list[dict[str, Any]], window: int = 5,
              tolerance: float = 0.05) -> list[dict[str, Any]]:
    """Rows per algorithm, stage, condition (and EEG decoder) over seeds."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in results:
        s = r["spec"]
        key = (s["algo"], s["stage"], s["condition"], s["eeg_model"], s["eeg_accuracy"])
        groups.setdefault(key, []).append(r)
    rows = []
    for (algo, stage, cond, eeg_model, eeg_acc), rs in groups.items():
        per = sorted((_run_summary(r, window, tolerance) for r in rs),
                     key=lambda p: p["seed_index"])
        finals = np.concatenate([np.asarray(r["final_test_successes"], float) for r in rs])
        rows.append({
            "algorithm": algo, "stage": stage, "condition": cond,
            "ball": parse_condition(cond)[0], "friction": parse_condition(cond)[1],
            "eeg_model": eeg_model, "eeg_accuracy": eeg_acc,
            "test_success_mean": float(finals.mean()),
            "test_success_max": float(max(p["test_success_max"] for p in per)),
            "test_success_mean_after_convergence": float(np.mean(
                [p["test_success_mean_after_convergence"] for p in per])),
            "episodes_to_converge": float(np.mean([p["episodes_to_converge"] for p in per])),
            "timesteps": int(np.mean([p["timesteps"] for p in per])),
            "demonstration_transitions": int(np.mean([p["demonstration_transitions"]
                                                      for p in per])),
            "seeds": len(per), "final_test_episodes": int(finals.size),
            "code_versions": sorted({label for p in per for label in _code_labels(p["code"])}),
            "per_seed": per,
        })
    return rows


def _anchors(config: Seed002Config, specs: list[RunSpec], rng_seed: int) -> list[dict]:
    if config.anchor_episodes == 0:
        return []
    out = []
    seen = sorted({(s.stage, s.condition) for s in specs})
    base = int(np.random.SeedSequence(rng_seed).generate_state(1)[0] // 4)
    for stage, cond in seen:
        ball, friction = parse_condition(cond)
        t = time.perf_counter()
        a = measure_anchors(n_episodes=config.anchor_episodes, seed=base, stage=stage,
                            ball=ball, friction=friction)
        out.append({"stage": stage, "condition": cond, "n_episodes": a.n_episodes,
                    "random_success": a.random_success, "oracle_success": a.oracle_success,
                    "random_return": a.random_return, "oracle_return": a.oracle_return,
                    "textbook_success": a.textbook_success,
                    "textbook_return": a.textbook_return,
                    "seed": base, "wall_s": time.perf_counter() - t})
        logger.info("anchors s%d %s: random %.2f textbook %.2f oracle %.2f", stage, cond,
                    a.random_success, a.textbook_success, a.oracle_success)
    return out


def oracle_on_final_episodes(config: Seed002Config, results: list[dict[str, Any]]
                             ) -> list[dict[str, Any]]:
    """The physics oracle on the final test episodes that the runs were tested on.

    Every algorithm of a stage, condition and seed is tested on the same final episodes
    (``final_base``); the oracle plays those starts too, so a row's ratio to it is a
    paired comparison (:func:`add_paired_oracle`), not one between two samples of starts.
    Skipped (empty) when ``anchor_episodes`` is 0. An episode takes 0.1-0.8 s at stage
    3 on one core (measured; the boccia balls' searches are the longest), so the
    paper plan's 24 Table I runs add about half an hour to their day of training.

    Returns
    -------
    list of dict
        Per stage, condition and seed index: ``final_base``, ``n_episodes``,
        ``successes`` (one bool per episode), ``oracle_success`` and ``wall_s``.
    """
    if config.anchor_episodes == 0:
        return []
    starts: dict[tuple[int, str, int], int] = {}
    for r in results:
        s = r["spec"]
        starts.setdefault((s["stage"], s["condition"], s["seed_index"]),
                          int(r["seeds"]["final_base"]))
    out = []
    for (stage, cond, seed_index), base in sorted(starts.items()):
        t = time.perf_counter()
        env = PrecisionBallEnv(**env_kwargs(stage, cond))
        oracle = PhysicsOracle(env)
        wins = [oracle.play(seed=base + k)["success"] for k in range(config.n_final_episodes)]
        env.close()
        out.append({"stage": stage, "condition": cond, "seed_index": seed_index,
                    "final_base": base, "n_episodes": len(wins), "successes": wins,
                    "oracle_success": float(np.mean(wins)),
                    "wall_s": time.perf_counter() - t})
        logger.info("oracle on the final episodes of s%d %s seed %d: %.2f", stage, cond,
                    seed_index, out[-1]["oracle_success"])
    return out


def add_paired_oracle(rows: list[dict[str, Any]], finals: list[dict[str, Any]]) -> None:
    """Give each row (and its ``per_seed``) the oracle on its own final episodes.

    Adds ``oracle_success_same_episodes`` (pooled over the row's seeds) and
    ``fraction_of_oracle`` (``test_success_mean`` over it; None where the oracle won
    none), both None where :func:`oracle_on_final_episodes` did not play a seed's
    episodes.
    """
    by_key = {(f["stage"], f["condition"], f["seed_index"]): f for f in finals}
    for row in rows:
        played = [by_key.get((row["stage"], row["condition"], p["seed_index"]))
                  for p in row["per_seed"]]
        for p, f in zip(row["per_seed"], played):
            p["oracle_success_same_episodes"] = None if f is None else f["oracle_success"]
        if not played or any(f is None for f in played):
            row["oracle_success_same_episodes"] = row["fraction_of_oracle"] = None
            continue
        wins = [w for f in played for w in f["successes"]]
        oracle = float(np.mean(wins))
        row["oracle_success_same_episodes"] = oracle
        row["fraction_of_oracle"] = row["test_success_mean"] / oracle if oracle > 0 else None


def _versions() -> dict[str, str]:
    out = versions()
    for name in ("stable-baselines3", "sb3-contrib", "torch", "imageio", "Pillow"):
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def _read_plan(path: Path) -> dict[str, Any]:
    """The stored plan of a study, or one line saying why it cannot be read."""
    try:
        plan = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(f"--resume {path}: not a readable plan ({type(err).__name__}); "
                         "the run directory is damaged, start a new run.") from None
    if not isinstance(plan, dict):
        raise InputError(f"--resume {path}: the plan is a {type(plan).__name__}, not a JSON "
                         "object; the run directory is damaged, start a new run.")
    return plan


def train_spec(spec: RunSpec, directory: Path, config: Seed002Config, rng_seed: int,
               advance: Callable[[int], None] | None = None) -> dict[str, Any]:
    """Train one run of the plan into ``directory`` (:func:`train_run` with the study's
    settings); the job an engine runs. Its directory's parent must be the study's
    ``runs/`` folder, on a filesystem this process sees."""
    import torch

    study = Path(directory).parent.parent
    if not (study / PLAN_FILENAME).exists():
        raise InputError(f"{study}: no {PLAN_FILENAME} here. A run on a Ray cluster writes "
                         "into the study's directory, so it must lie on a filesystem that "
                         "every node mounts at the same path (NFS, a shared volume).")
    torch.set_num_threads(config.torch_threads)
    a = cfg.ALGORITHMS[spec.algo]
    return train_run(
        spec, directory, algo_class=a["class"], her=a["her"],
        settings=cfg.algorithm_settings(spec.algo, config.size, config.n_envs),
        total_timesteps=config.total_timesteps, rng_seed=rng_seed,
        eval_freq=config.eval_freq, n_eval_episodes=config.n_eval_episodes,
        n_final_episodes=config.n_final_episodes, checkpoint_freq=config.checkpoint_freq,
        subproc=config.subproc, advance=advance or (lambda n: None))


def total_steps(config: Seed002Config) -> int:
    """Transitions the whole plan trains (for progress bars)."""
    return len(plan_runs(config)) * config.total_timesteps


def run(run_dir: Path, config: Seed002Config, rng_seed: int, *, resume: bool = False,
        on_total: Callable[[int], None] = lambda n: None,
        advance: Callable[[int], None] = lambda n: None,
        on_run: Callable[[str], None] = lambda name: None,
        engine: Engine | None = None) -> dict[str, Any]:
    """Run (or resume) the study in ``run_dir``; write and return ``seed002.json``.

    Parameters
    ----------
    run_dir : Path
        A fresh run run_dir (``new_run_dir``), or, with ``resume``, one that holds
        ``seed002_plan.json``.
    config : Seed002Config
        Ignored when resuming (the stored one is used).
    rng_seed : int
        Ignored when resuming (the stored one is used).
    resume : bool
        Continue a stopped study: finished runs are skipped, started ones continue
        from their last checkpoint.
    on_total, advance, on_run : callable
        Progress hooks: total transitions, new transitions, the run starting. On an
        engine that runs elsewhere, a run's transitions are told when it ends.
    engine : Engine, optional
        Where the runs go (:mod:`neurocoach.engine`); default: here, one after another.
        Each run draws from its own streams, so the engine changes no number.
    """
    import torch  # the rl extra's; the module itself imports without it

    run_dir = Path(run_dir).resolve()  # a job may run where another directory is current
    plan_path = run_dir / PLAN_FILENAME
    if resume:
        if (run_dir / RESULTS_FILENAME).exists():
            raise InputError(f"--resume {run_dir}: the study is complete "
                             f"({RESULTS_FILENAME} exists); nothing to resume.")
        if not plan_path.exists():
            raise InputError(f"--resume {run_dir}: no {PLAN_FILENAME}; not a seed002 run.")
        stored = _read_plan(plan_path)
        check_resumable(run_dir)
        if stored.get("experiment") != KIND:
            raise InputError(f"--resume {run_dir}: a {stored.get('experiment')!r} run, "
                             f"not {KIND!r}.")
        config = stored_config(Seed002Config, stored.get("config"), f"--resume {plan_path}")
        try:
            rng_seed = check_int("rng_seed", stored.get("rng_seed"), min_value=0)
        except InputError as err:
            raise InputError(f"--resume {plan_path}: the stored {err} The run directory is "
                             "damaged: start a new run.") from None
    else:
        write_json_exclusive(plan_path, {"experiment": KIND, "config": config.to_dict(),
                                         "rng_seed": int(rng_seed)})
    start = time.perf_counter()
    engine = engine or LocalEngine(1)
    threads = torch.get_num_threads()
    torch.set_num_threads(config.torch_threads)
    try:
        specs = plan_runs(config)
        on_total(len(specs) * config.total_timesteps)
        jobs = [(spec, run_dir / "runs" / spec.run_id, config, rng_seed,
                 advance if engine.in_process else None) for spec in specs]
        results = []
        if engine.in_process:
            for job in jobs:
                on_run(job[0].run_id)
                results.append(train_spec(*job))
        else:
            on_run(f"{len(specs)} runs on {engine.name}")
            cpus = cpus_per_run(config, specs)
            # closing: a failure here cancels the runs not yet read
            with closing(engine.imap(train_spec, jobs, num_cpus=cpus)) as done:
                for result in done:
                    results.append(result)
                    advance(config.total_timesteps)
        on_run("anchors")
        anchors = _anchors(config, specs, rng_seed)
        on_run("oracle on the final episodes")
        finals = oracle_on_final_episodes(config, results)
    finally:
        torch.set_num_threads(threads)
    window = cfg.STUDY["converge_window"][0]
    tol = cfg.STUDY["converge_tolerance"][0]
    plain = [r for r in results if r["spec"]["eeg_model"] is None]
    eeg = [r for r in results if r["spec"]["eeg_model"] is not None]
    rows = summarize(plain, window, tol)
    eeg_rows = summarize(eeg, window, tol)
    add_paired_oracle(rows + eeg_rows, finals)
    if eeg_rows:
        # the perfect-decoder reference: the same agent on the env's own reward
        ref = [r for r in rows if r["algorithm"] == config.eeg_algorithm
               and r["stage"] == config.eeg_stage and r["condition"] == DEFAULT_CONDITION]
        eeg_rows = ref[:1] + eeg_rows
    on_run("figures")
    files = seed002_figures.write_all(run_dir, results, rows, eeg_rows, SEED002_REPORTED)
    gif = write_gif(run_dir, results) if config.gif else {"path": None,
                                                                  "reason": "gif disabled"}
    out = {
        "experiment": KIND, "size": config.size, "rng_seed": int(rng_seed),
        "config": {"study": config.to_dict(),
                   "algorithms": {a: {"class": cfg.ALGORITHMS[a]["class"],
                                      "her": cfg.ALGORITHMS[a]["her"],
                                      "settings": {k: {"value": v[0], "source": v[1]}
                                                   for k, v in
                                                   cfg.ALGORITHMS[a]["settings"].items()},
                                      "effective": cfg.algorithm_settings(a, config.size,
                                                                          config.n_envs)}
                                  for a in config.algorithms},
                   "small_overrides": cfg.SMALL_OVERRIDES if config.size == "small" else {},
                   "structure": {k: {"value": v[0], "source": v[1]}
                                 for k, v in cfg.STUDY.items()},
                   "env_ids": {"stage": "neurocoach/PrecisionBall-v0 (stage, ball, friction)"}},
        "versions": _versions(),
        "definitions": {
            "episode_success": "terminated with the goal met (is_success on a terminal step)",
            "converged": (f"first evaluation after which the {window}-evaluation trailing "
                          f"moving average of test success stays within {tol} of its "
                          "final value"),
            "test_success_mean": (f"mean over seeds x {config.n_final_episodes} final test "
                                  "episodes (no exploration)"),
            "test_success_max": "max over seeds of the test curve's max after convergence",
            "test_success_mean_after_convergence": "mean over seeds of the test curve's "
                                                   "mean after convergence (Table I 'mean')",
            "episodes_to_converge": "training episodes up to convergence, mean over seeds",
            "demonstration_transitions": ("the physics oracle's transitions a run learnt "
                                          "from (ddpg_her_demo, bc, shot), mean over "
                                          "seeds; not counted in timesteps"),
            "oracle_success_same_episodes": ("the physics oracle on the row's own final "
                                             "test episodes (the same starts), pooled "
                                             "over its seeds"),
            "fraction_of_oracle": "test_success_mean / oracle_success_same_episodes",
            "eeg": "decoder with false_alarm = miss = 1 - accuracy; test on the true outcome",
        },
        "results": rows,
        "eeg": {"rows": eeg_rows, "algorithm": config.eeg_algorithm,
                "stage": config.eeg_stage,
                "why_no_her": "relabelled goals were never seen by an observer"},
        "anchors": anchors,
        "oracle_final_episodes": finals,
        "curves": {r["run_id"]: {"columns": ["timesteps", "episodes", "train_success",
                                             "test_success"],
                                 "rows": [[e["timesteps"], e["episodes"], e["train_success"],
                                           e["test_success"]] for e in r["evals"]]}
                   for r in results},
        "figures": files, "gif": gif,
        "wall_s": time.perf_counter() - start,
        "engine": engine.describe(),
        "seed_reported": SEED002_REPORTED,
    }
    write_json_exclusive(run_dir / RESULTS_FILENAME, out)
    return out
