"""Seed 001's figures.

* The Q-values of a run that found the chosen basket (the seed's Figs. 4-5).
* ``learners.png``: per participant, each learner's share of runs that found the chosen
  basket (Wilson 95 % interval) and its median steps (95 % interval), on the replay and
  on the simulated observers, beside what the seed reports for Q-learning (P1 92 % in
  about 70 steps, P2 75 % in about 100) as dashed lines.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from neurocoach.learn.basket_learners import N_BASKETS, LearnerOutcome
from neurocoach.report.seed001_tables import short_name

__all__ = ["learner_figure", "q_value_figure"]


def q_value_figure(path: Path, title: str, outcome: LearnerOutcome, chosen0: int) -> dict:
    """Plot Q-values per action against steps for the first run that found the basket."""
    found = np.flatnonzero(outcome.found(chosen0))
    run_index = int(found[0]) if found.size else 0
    q = outcome.trace[:, run_index, :]
    steps = int(outcome.steps[run_index])
    fig = Figure(figsize=(6.4, 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    x = np.arange(1, steps + 1)
    for a in range(N_BASKETS):
        label = f"basket {a + 1}" + (" (chosen)" if a == chosen0 else "")
        ax.plot(x, q[:steps, a], lw=2.0 if a == chosen0 else 1.2, label=label)
    ax.set_xlabel("step")
    ax.set_ylabel("Q-value")
    ax.set_title(f"{title} (run {run_index})", fontsize=9)
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=100)
    return {"file": path.name, "run": run_index, "steps": steps,
            "found": bool(outcome.found(chosen0)[run_index])}


def learner_figure(path: Path, results: dict) -> str | None:
    """Found share and median steps per learner and participant, the seed's beside.

    Parameters
    ----------
    path : Path
    results : dict
        ``seed001.json``'s content: ``replay`` and ``simulation`` (each with
        ``participants`` -> ``learners``) and ``seed_reported``.

    Returns
    -------
    str or None
        The file's name; None when no participant was run.
    """
    paths = [(key, label) for key, label in (("replay", "replay of Tables III-IV"),
                                              ("simulation", "simulated observers"))
             if results[key]["participants"]]
    participants = list(dict.fromkeys(p for key, _ in paths for p in
                                      results[key]["participants"]))
    if not participants:
        return None
    reported = results["seed_reported"]["q_learning"]
    learners = list(results[paths[0][0]]["participants"][participants[0]]["learners"])
    y = np.arange(len(learners))
    height = 0.8 / len(paths)
    fig = Figure(figsize=(11, 1.2 + 0.32 * len(learners) * len(participants)))
    FigureCanvasAgg(fig)
    axes = fig.subplots(len(participants), 2, squeeze=False, sharey=True)
    for row, p in enumerate(participants):
        share_ax, steps_ax = axes[row]
        for k, (key, label) in enumerate(paths):
            part = results[key]["participants"].get(p)
            if part is None:
                continue
            rs = [part["learners"][name] for name in learners]
            offset = (k - (len(paths) - 1) / 2) * height
            share = np.array([r["success_share"] for r in rs])
            lo, hi = np.array([r["success_ci95"] for r in rs]).T
            share_ax.barh(y + offset, share, height, xerr=[share - lo, hi - share],
                          capsize=2, color=f"C{k}", label=label)
            steps = np.array([r["median_steps"] for r in rs])
            slo, shi = np.array([r["median_steps_ci95"] for r in rs]).T
            steps_ax.barh(y + offset, steps, height, xerr=[steps - slo, shi - steps],
                          capsize=2, color=f"C{k}", label=label)
        if p in reported:
            share_ax.axvline(reported[p]["success_share"], color="k", ls="--", lw=1,
                             label=f"seed 001, Q-learning: {reported[p]['success_share']:.0%}")
            steps_ax.axvline(reported[p]["steps"], color="k", ls="--", lw=1,
                             label=f"seed 001, Q-learning: ~{reported[p]['steps']} steps")
            share_ax.set_title(f"{p}: found; dashed: seed 001's Q-learning, "
                               f"{reported[p]['success_share']:.0%}", fontsize=9)
            steps_ax.set_title(f"{p}: steps; dashed: seed 001's Q-learning, "
                               f"~{reported[p]['steps']}", fontsize=9)
        share_ax.set_xlim(0, 1.02)
        share_ax.set_yticks(y, [short_name(n) for n in learners], fontsize=7)
        share_ax.set_ylabel(p)
    axes[0, 0].invert_yaxis()  # the axes share y: once for all, the first learner on top
    axes[-1, 0].set_xlabel("share of runs that found the chosen basket (95 % Wilson)")
    axes[-1, 1].set_xlabel("median steps to the answer (95 % interval)")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    keep = [i for i, label in enumerate(labels) if not label.startswith("seed 001")]
    fig.legend([handles[i] for i in keep], [labels[i] for i in keep], loc="upper right",
               fontsize=8, ncol=len(keep), frameon=False)
    fig.suptitle("Seed 001: finding the chosen basket from decoded ErrPs, per learner",
                 fontsize=10, x=0.02, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(path, dpi=110)
    return path.name
