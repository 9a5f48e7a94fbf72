"""Seed 001's figures: the Q-values of a run that found the chosen basket (the seed's Fig. 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from neurocoach.learn.basket_learners import N_BASKETS, LearnerOutcome

__all__ = ["q_value_figure"]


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
