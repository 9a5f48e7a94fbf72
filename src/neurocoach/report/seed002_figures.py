"""Figures and tables of the seed 002 study (matplotlib, Agg).

* ``fig3_rewards.png``: training episode return per training step, smoothed over 100
  episodes (the seed's ``w = 100``), one panel per stage and algorithm, one line per seed
  (the seed's Fig. 3; its lines are MPI workers); the plateau the seed's text reports for
  that algorithm and stage as a dashed black line.
* ``fig4_train_success.png`` / ``fig5_test_success.png``: train and test success per
  evaluation against training episodes, one panel per stage, mean over seeds per
  algorithm (the seed's Figs. 4 and 5 show DDPG+HER alone); the DDPG+HER success the
  seed's text reports for that stage (a level, or at stage 3 a maximum) as a dashed
  black line.
* ``table1.csv``: Table I, ours beside the seed's (``seed_*`` columns).
* ``eeg_accuracy.png``: final test success against the decoder's balanced accuracy: each
  seed a dot, the mean over seeds with its standard error.
"""

from __future__ import annotations

import csv
import logging
from pathlib import Path
from typing import Any

import numpy as np

logger = logging.getLogger(__name__)

__all__ = ["reward_reference", "success_reference", "success_spread", "write_all"]

#: How the seed's reference lines are drawn (dashed black, under our curves).
_REFERENCE = dict(color="k", ls="--", lw=1, zorder=1)


def reward_reference(reported: dict[str, Any], algo: str, stage: int) -> float | None:
    """The mean reward plateau seed 002's text reports for ``algo`` at ``stage`` (Fig. 3).

    None where the text gives none (an algorithm it did not run, DDPG at stage 1).
    """
    return reported["fig3_mean_reward"].get(algo, {}).get(f"stage{stage}")


def success_reference(reported: dict[str, Any], key: str, stage: int
                      ) -> tuple[float, str] | None:
    """DDPG+HER's success at ``stage`` in seed 002's text (Figs. 4-5), and how to read it.

    ``key`` is ``"train_success"`` or ``"test_success"``. Stages 1 and 2 report the level
    reached (train 0.7 and 0.8, test 1.0); stage 3 reports maxima (train 0.2, test 0.84).
    """
    which = "train" if key == "train_success" else "test"
    values = reported["ddpg_her_success"].get(f"stage{stage}", {})
    if which in values:
        return float(values[which]), f"seed 002, DDPG+HER {which}: {values[which]:g}"
    if f"{which}_max" in values:
        return (float(values[f"{which}_max"]),
                f"seed 002, DDPG+HER {which} max: {values[f'{which}_max']:g}")
    return None


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _smooth(y: np.ndarray, w: int) -> np.ndarray:
    if y.size == 0:
        return y
    c = np.concatenate([[0.0], np.cumsum(y)])
    i = np.arange(y.size)
    lo = np.maximum(0, i - w + 1)
    return (c[i + 1] - c[lo]) / (i + 1 - lo)


def _plain(results):
    return [r for r in results if r["spec"]["eeg_model"] is None]


def fig3_rewards(path: Path, results: list[dict[str, Any]], reported: dict[str, Any]) -> None:
    """The seed's Fig. 3: smoothed training reward per step, stage x algorithm, with the
    plateau the seed reports (:func:`reward_reference`)."""
    plt = _plt()
    rs = [r for r in _plain(results) if r["spec"]["condition"] == "default:0.1"]
    stages = sorted({r["spec"]["stage"] for r in rs})
    algos = list(dict.fromkeys(r["spec"]["algo"] for r in rs))
    if not rs:
        return
    fig, axes = plt.subplots(len(stages), len(algos), figsize=(3.2 * len(algos),
                                                               2.6 * len(stages)),
                             squeeze=False, sharey="row")
    for i, st in enumerate(stages):
        for j, a in enumerate(algos):
            ax = axes[i, j]
            for r in rs:
                if r["spec"]["stage"] == st and r["spec"]["algo"] == a and r["train_episodes"]:
                    e = np.asarray(r["train_episodes"], dtype=float)
                    ax.plot(e[:, 0], _smooth(e[:, 1], 100), lw=1,
                            label=f"seed {r['spec']['seed_index']}")
            plateau = reward_reference(reported, a, st)
            if plateau is not None:
                ax.axhline(plateau, **_REFERENCE, label=f"seed 002: {plateau:g}")
            ax.set_title(f"{a}, stage {st}", fontsize=9)
            ax.set_xlabel("training step")
            if j == 0:
                ax.set_ylabel("episode reward (w=100)")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _success_fig(path: Path, results, key: str, label: str, reported: dict[str, Any]) -> None:
    plt = _plt()
    rs = [r for r in _plain(results) if r["spec"]["condition"] == "default:0.1"]
    stages = sorted({r["spec"]["stage"] for r in rs})
    if not rs:
        return
    fig, axes = plt.subplots(1, len(stages), figsize=(4 * len(stages), 3), squeeze=False)
    for i, st in enumerate(stages):
        ax = axes[0, i]
        for a in dict.fromkeys(r["spec"]["algo"] for r in rs):
            curves = [r["evals"] for r in rs if r["spec"]["stage"] == st
                      and r["spec"]["algo"] == a]
            if not curves:
                continue
            n = min(len(c) for c in curves)
            x = np.mean([[c[k]["episodes"] for k in range(n)] for c in curves], axis=0)
            ys = np.array([[np.nan if c[k][key] is None else c[k][key] for k in range(n)]
                           for c in curves])
            seen = np.isfinite(ys).any(axis=0)  # train success is None before any episode
            ax.plot(x[seen], np.nanmean(ys[:, seen], axis=0), marker=".", lw=1, label=a)
        reference = success_reference(reported, key, st)
        if reference is not None:
            ax.axhline(reference[0], **_REFERENCE, label=reference[1])
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(f"stage {st}", fontsize=9)
        ax.set_xlabel("training episodes")
        ax.set_ylabel(label)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table1_csv(path: Path, rows: list[dict[str, Any]], reported: dict[str, Any]) -> None:
    """Table I: our DDPG+HER stage-3 rows beside the seed's."""
    seed = {r["condition"]: r for r in reported["table_i"]}
    ours = {r["condition"]: r for r in rows if r["algorithm"] == "ddpg_her"
            and r["stage"] == 3 and r["eeg_model"] is None}
    conds = list(seed) + [c for c in ours if c not in seed]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["condition", "ball", "friction", "seeds", "timesteps",
                    "test_success_mean", "test_success_max",
                    "test_success_mean_after_convergence", "episodes_to_converge",
                    "seed_test_success_max", "seed_test_success_mean",
                    "seed_episodes_to_converge"])
        for c in conds:
            o, s = ours.get(c), seed.get(c)
            w.writerow([c, (o or s)["ball"], (o or s)["friction"],
                        o["seeds"] if o else "", o["timesteps"] if o else "",
                        *(f"{o[k]:.4f}" if o else "" for k in
                          ("test_success_mean", "test_success_max",
                           "test_success_mean_after_convergence")),
                        f"{o['episodes_to_converge']:.0f}" if o else "",
                        *((s["test_success_max"], s["test_success_mean"],
                           s["episodes_to_converge"]) if s else ("", "", ""))])


def success_spread(row: dict[str, Any]) -> float:
    """Standard error of a row's final test success, over its seeds.

    The seed is the unit of replication: RL runs of one setting differ far more from
    seed to seed than 100 test episodes of one run do. With one seed, the binomial
    standard error of its final episodes.

    Parameters
    ----------
    row : dict
        A ``results`` or ``eeg`` row: ``per_seed`` (each with ``final_test_success``),
        ``test_success_mean`` and ``final_test_episodes``.
    """
    values = np.array([p["final_test_success"] for p in row["per_seed"]], dtype=float)
    if values.size >= 2:
        return float(values.std(ddof=1) / np.sqrt(values.size))
    p = float(row["test_success_mean"])
    return float(np.sqrt(p * (1 - p) / max(int(row["final_test_episodes"]), 1)))


def spread_caption(rows: list[dict[str, Any]]) -> str:
    """What the error bars of :func:`success_spread` are, for these rows.

    "s.e. over seeds" only where every row has two seeds or more; one seed per row is
    the binomial s.e. of its final episodes; a mix says both.
    """
    counts = {len(r["per_seed"]) >= 2 for r in rows}
    if counts == {True}:
        return "mean, s.e. over seeds; dots: seeds"
    if counts == {False}:
        return "one seed: binomial s.e. of its final test episodes"
    return "mean, s.e. over seeds (one seed: binomial over its episodes); dots: seeds"


def eeg_fig(path: Path, eeg_rows: list[dict[str, Any]]) -> None:
    """Final test success against decoder accuracy, per reward model.

    Each seed's final success is a small dot; the line joins the means over seeds, with
    their standard error (:func:`success_spread`).
    """
    if not eeg_rows:
        return
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    # (model, colour, label, x offset: raw and surrogate side by side at one accuracy)
    series = [(None, "k", "env reward", 0.0), ("raw", "C0", "raw", -0.004),
              ("surrogate", "C1", "surrogate", 0.004)]
    for model, colour, label, dx in series:
        rs = [r for r in eeg_rows if r["eeg_model"] == model]
        if not rs:
            continue
        # the env-reward row has no accuracy: its decoder is the truth (1.0)
        acc = [1.0 if model is None else r["eeg_accuracy"] for r in rs]
        order = np.argsort(acc)
        rs, x = [rs[i] for i in order], np.asarray(acc)[order] + dx
        for xi, r in zip(x, rs):
            seeds = [p["final_test_success"] for p in r["per_seed"]]
            ax.plot([xi] * len(seeds), seeds, ".", color=colour, alpha=0.4, ms=4)
        ax.errorbar(x, [r["test_success_mean"] for r in rs],
                    yerr=[success_spread(r) for r in rs], fmt="*" if model is None else "o-",
                    ms=9 if model is None else 5, capsize=3, color=colour, label=label)
    ax.set_xlabel("decoder balanced accuracy")
    ax.set_ylabel("test success (true outcome)")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=8, title=spread_caption(eeg_rows), title_fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_all(directory: Path, results, rows, eeg_rows, reported) -> list[str]:
    """Write every figure and the Table I CSV into ``directory``; their names."""
    directory = Path(directory)
    fig3_rewards(directory / "fig3_rewards.png", results, reported)
    _success_fig(directory / "fig4_train_success.png", results, "train_success",
                 "train success", reported)
    _success_fig(directory / "fig5_test_success.png", results, "test_success", "test success",
                 reported)
    table1_csv(directory / "table1.csv", rows, reported)
    eeg_fig(directory / "eeg_accuracy.png", eeg_rows)
    return sorted(p.name for p in directory.iterdir() if p.suffix in (".png", ".csv"))
