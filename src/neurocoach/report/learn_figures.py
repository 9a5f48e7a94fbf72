"""The learner comparison's figures (``neurocoach learn compare``), matplotlib Agg.

* ``fig6_winning_action.png``: seed 000's Fig. 6 as small multiples, one panel per kind
  of learner (the seed's rules, automata, value learners and bandits, deep agents), each
  curve with its 95 % band over runs, and the seed's normalised rule in grey in every
  panel for reference.
* ``oracle_ratio.png``: the headline numbers as curves: the planned throw's success over
  the oracle's against the decoder's accuracy (at one budget) and against the budget (at
  one accuracy), for the seed's rules and the best other learners, with the goal (0.9)
  and the grid's random and best throws as reference lines.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["learner_family", "save_fig6", "save_oracle_ratio", "headline_learners"]

_AUTOMATA = {"lri", "lrp", "pursuit", "factored-lri", "factored-pursuit"}
_VALUE_AND_BANDITS = {"q-learning", "double-q", "maxmin-q", "ucb1", "thompson"}
#: The panels of Fig. 6, in order.
FAMILIES = ("seed 000's rules", "automata", "value learners and bandits",
            "deep agents (Stable-Baselines3)")
_REWARD_STYLES = {"raw": "-", "surrogate": "--", "posterior": ":"}
_SEED_REFERENCE = "seed-normalised"


def learner_family(name: str) -> str:
    """Which panel of Fig. 6 a learner belongs to (one of :data:`FAMILIES`)."""
    base = name.split("+")[0].split("@")[0]
    if base.startswith("seed-"):
        return FAMILIES[0]
    if base in _AUTOMATA:
        return FAMILIES[1]
    if base in _VALUE_AND_BANDITS:
        return FAMILIES[2]
    return FAMILIES[3]


def _reward(name: str) -> str:
    return name.split("@")[0].split("+")[1] if "+" in name else "raw"


def save_fig6(fig6: dict[str, Any], path: Path, accuracy: float = 0.9) -> Path | None:
    """Plot the Fig. 6 curves at one decoder accuracy as small multiples; None if absent.

    Parameters
    ----------
    fig6 : dict
        ``compare.json``'s ``fig6``: ``curves`` and ``se`` (learner -> channel key ->
        list over trials) and ``runs``.
    path : Path
    accuracy : float
        The binary channel's accuracy whose curves are drawn.
    """
    key = str(accuracy)
    curves = {name: c[key] for name, c in fig6["curves"].items() if key in c}
    if not curves:
        return None
    families = [f for f in FAMILIES if any(learner_family(n) == f for n in curves)]
    n_cols = min(2, len(families))
    n_rows = -(-len(families) // n_cols)
    fig, axes = plt.subplots(n_rows, n_cols, figsize=(6 * n_cols, 4 * n_rows), sharey=True,
                             squeeze=False)
    colours = plt.get_cmap("tab10").colors
    for ax, family in zip(axes.flat, families):
        names = sorted(n for n in curves if learner_family(n) == family)
        bases = list(dict.fromkeys(n.split("+")[0].split("@")[0] for n in names))
        if family != FAMILIES[0] and _SEED_REFERENCE in curves:
            reference = np.asarray(curves[_SEED_REFERENCE])
            ax.plot(np.arange(1, len(reference) + 1), reference, color="0.6", lw=1.2,
                    label=f"{_SEED_REFERENCE} (seed 000's rule)")
        for name in names:
            curve = np.asarray(curves[name], dtype=float)
            se = np.asarray(fig6["se"][name][key], dtype=float)
            t = np.arange(1, len(curve) + 1)
            colour = colours[bases.index(name.split("+")[0].split("@")[0]) % len(colours)]
            ax.plot(t, curve, _REWARD_STYLES.get(_reward(name), "-"), color=colour, lw=1.2,
                    label=f"{name} ({fig6['runs'][name][key]} runs)")
            if np.isfinite(se).all():
                ax.fill_between(t, curve - 1.96 * se, curve + 1.96 * se, color=colour,
                                alpha=0.15, lw=0)
        ax.set_title(family, fontsize=10)
        ax.set_xlabel("trial per state")
        ax.set_ylim(0, 1)
        ax.legend(fontsize=6.5, loc="upper left", ncol=2 if len(names) > 6 else 1)
    for ax in axes[:, 0]:
        ax.set_ylabel("P(chosen action is a winning action)")
    for ax in axes.flat[len(families):]:
        ax.set_visible(False)
    fig.suptitle(f"Winning-action selection (seed 000's Fig. 6), decoder balanced accuracy "
                 f"{accuracy}; bands: 95 % over runs; solid: decoded bit, dashed: surrogate, "
                 "dotted: posterior", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def headline_learners(rows: list[dict[str, Any]], accuracy: float, budget: int,
                      n_best: int = 4) -> list[str]:
    """The seed's rules and the ``n_best`` best other learners at (accuracy, budget)."""
    cell = [r for r in rows if r["decoder_accuracy"] == accuracy and r["budget"] == budget
            and r.get("channel", "binary") == "binary"]
    seed = sorted(r["learner"] for r in cell if r["learner"].startswith("seed-"))
    others = sorted((r for r in cell if not r["learner"].startswith("seed-")),
                    key=lambda r: -r["oracle_ratio"])
    return seed + [r["learner"] for r in others[:n_best]]


def _errorbar(ax, rows, x_key, label, **style):
    rows = sorted(rows, key=lambda r: r[x_key])
    x = np.array([r[x_key] for r in rows], dtype=float)
    y = np.array([r["oracle_ratio"] for r in rows])
    lo = np.array([r["ci95"][0] for r in rows])
    hi = np.array([r["ci95"][1] for r in rows])
    ax.errorbar(x, y, yerr=[y - lo, hi - y], capsize=2, label=label, **style)


def save_oracle_ratio(results: dict[str, Any], path: Path, accuracy: float = 0.9,
                      budget: int = 50) -> Path | None:
    """Oracle ratio against decoder accuracy and against budget; None without rows.

    ``accuracy`` and ``budget`` fall back to the largest ones run when they were not.
    The EEG channel's rows (a measured accuracy) are drawn as open markers.
    """
    rows = [r for r in results["results"] if r.get("action_space", "grid") == "grid"]
    binary = [r for r in rows if r.get("channel", "binary") == "binary"]
    if not binary:
        return None
    accuracies = sorted({r["decoder_accuracy"] for r in binary})
    budgets = sorted({r["budget"] for r in binary})
    accuracy = accuracy if accuracy in accuracies else accuracies[-1]
    budget = budget if budget in budgets else budgets[-1]
    names = headline_learners(binary, accuracy, budget)
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6), sharey=True)
    colours = plt.get_cmap("tab10").colors
    for i, name in enumerate(names):
        style = dict(color="k" if name.startswith("seed-") else colours[i % len(colours)],
                     ls=("-", "--", ":")[i % 3] if name.startswith("seed-") else "-",
                     marker="o", ms=4, lw=1.2)
        mine = [r for r in binary if r["learner"] == name]
        _errorbar(left, [r for r in mine if r["budget"] == budget], "decoder_accuracy", name,
                  **style)
        _errorbar(right, [r for r in mine if r["decoder_accuracy"] == accuracy], "budget",
                  name, **style)
        eeg = [r for r in rows if r.get("channel") == "eeg" and r["learner"] == name
               and r["budget"] == budget]
        if eeg:
            _errorbar(left, eeg, "decoder_accuracy", f"{name}, EEG channel", color=style["color"],
                      marker="D", mfc="none", ms=7, ls="none")
    reference = results.get("reference", {})
    for ax in (left, right):
        ax.axhline(0.9, color="tab:red", ls="--", lw=1, label="goal: 0.9 of the oracle")
        ax.axhline(1.0, color="k", lw=0.6)
        if "random_grid_action_ratio" in reference:
            ax.axhline(reference["random_grid_action_ratio"], color="0.5", ls=":", lw=1,
                       label="a random grid throw")
        if "best_grid_action_ratio" in reference:
            ax.axhline(reference["best_grid_action_ratio"], color="0.5", ls="-.", lw=1,
                       label="the best grid throw")
    left.set_xlabel("decoder balanced accuracy")
    left.set_title(f"{budget} trials per state", fontsize=10)
    right.set_xlabel("trials per state (budget)")
    right.set_xscale("log")
    right.set_xticks(budgets, [str(b) for b in budgets])
    right.minorticks_off()
    right.set_title(f"decoder balanced accuracy {accuracy}", fontsize=10)
    left.set_ylabel("planned throw's success / oracle's")
    right.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.suptitle("The planned throw against the physics oracle (mean over runs, 95 % "
                 "bootstrap interval); black: seed 000's rules", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
