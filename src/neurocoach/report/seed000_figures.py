"""Figures of a seed-000 run, drawn from its results (PNG, matplotlib's Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from neurocoach.learn.automaton import LearningAutomaton  # noqa: E402

DISTANCES = ("4", "5", "6", "7")


def _robot_by_state(results: dict[str, Any], path: Path) -> None:
    rows = results["robot"]["by_state"]
    reported = results["seed_reported"]["robot"]["by_state"]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(11, 4))
    ax.bar(x - 0.2, [r["success_rate"] or 0 for r in rows], 0.4, label="robot (ours)")
    ax.bar(x + 0.2, [r["expert_success_rate"] or 0 for r in rows], 0.4,
           label="experts while teaching (ours)")
    ax.plot(x, [r["robot_success"] for r in reported], "k_", markersize=9,
            label="robot, seed 000 Table V (reported)")
    ax.set_xticks(x[::3], [f"{r['distance_ft']}ft\nt{r['tilt_deg'][0]:.0f}"
                           for r in rows[::3]], fontsize=7)
    ax.set_ylim(0, 1)
    ax.set_ylabel("share of throws through the ring")
    ax.set_title("Success per state (36 states: distance, tilt bin, pan bin)")
    ax.legend(fontsize=8, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _precision_by_distance(results: dict[str, Any], path: Path) -> None:
    """Seed 000's Fig. 7: its bin on the left, the mean over each distance's nine bins right.

    The paper prints no values for Fig. 7; its text's 81 % within 6 in (all states) is
    drawn as the seed's reference line on both panels.
    """
    fig7 = results["robot"]["fig7"]
    seed_within_6in = results["seed_reported"]["robot"]["within_6in_text"]
    bin_ = fig7["bin"]
    panels = (
        ("by_distance", f"Fig. 7's bin: tilt [{bin_['tilt_deg'][0]:.0f}, "
                        f"{bin_['tilt_deg'][1]:.0f}) deg, pan [{bin_['pan_deg'][0]:.0f}, "
                        f"{bin_['pan_deg'][1]:.0f}) deg"),
        ("all_bins_by_distance", "mean over the nine bins of each distance"),
    )
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, (key, title) in zip(axes, panels, strict=True):
        for inches, marker in ((6, "o"), (8, "s"), (10, "^")):
            values = [fig7[key][d][f"within_{inches}in"] for d in DISTANCES]
            ax.plot(DISTANCES, values, marker=marker, label=f'ours, within {inches}"',
                    clip_on=False)
        ax.axhline(seed_within_6in, color="k", linestyle="--", linewidth=1,
                   label='seed 000 text: within 6", all states')
        ax.set_xlabel("distance of the box (ft)")
        ax.set_title(title, fontsize=9)
        ax.set_ylim(0, 1.02)
    axes[0].set_ylabel("share of robot throws")
    axes[1].legend(fontsize=8, loc="lower left")
    fig.suptitle("Robot precision (seed 000 Fig. 7; the paper prints no values for it)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _coaching(results: dict[str, Any], path: Path) -> None:
    ours = results["coaching"]["by_distance_all_bins"]
    seed = results["seed_reported"]["coaching"]["by_distance"]
    x = np.arange(len(DISTANCES))
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.bar(x - 0.2, [ours[d]["robot_within_6in"] or 0 for d in DISTANCES], 0.4,
           label="robot-coached (ours)")
    ax.bar(x + 0.2, [ours[d]["human_within_6in"] or 0 for d in DISTANCES], 0.4,
           label="human-coached (ours)")
    ax.plot(x - 0.2, [seed[d]["robot_within_6in"] for d in DISTANCES], "k_", markersize=14,
            label="seed 000 Table VI (reported)")
    ax.plot(x + 0.2, [seed[d]["human_within_6in"] for d in DISTANCES], "k_", markersize=14)
    ax.set_xticks(x, [f"{d} ft" for d in DISTANCES])
    ax.set_ylim(0, 1)
    ax.set_ylabel('children\'s throws within 6"')
    ax.set_title("Coaching: robot vs human demonstrator\n(ours: all 9 pan-tilt bins; "
                 "seed: tilt [0,10), pan [-15,0))", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _sapm(sapm: LearningAutomaton, experts: list[LearningAutomaton], path: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    n_top = 20
    for state in (0, 13, 35):
        row = np.sort(sapm.row(state))[::-1][:n_top]
        axes[0].plot(np.arange(1, n_top + 1), row, marker=".", label=f"state {state}")
    axes[0].axhline(1.0 / sapm.n_actions, color="grey", lw=0.8, ls=":", label="1/m")
    axes[0].set_yscale("log")
    axes[0].set_xlabel("rank of action")
    axes[0].set_ylabel("averaged SAPM probability")
    axes[0].set_title("Top actions of the averaged SAPM")
    axes[0].legend(fontsize=8)
    best = [max(e.probability(s, e.best(s)) for s in range(e.n_states)) for e in experts]
    axes[1].bar(np.arange(len(experts)), best)
    axes[1].set_xlabel("expert")
    axes[1].set_ylabel("largest probability in any state")
    axes[1].set_title("Each expert's SAPM")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def save_figures(results: dict[str, Any], sapm: LearningAutomaton,
                 experts: list[LearningAutomaton], run_dir: Path) -> list[str]:
    """Draw the run's figures into ``run_dir``; return their file names."""
    names = {
        "robot_by_state.png": lambda p: _robot_by_state(results, p),
        "robot_precision_by_distance.png": lambda p: _precision_by_distance(results, p),
        "coaching_by_distance.png": lambda p: _coaching(results, p),
        "sapm.png": lambda p: _sapm(sapm, experts, p),
    }
    for name, draw in names.items():
        draw(Path(run_dir) / name)
    return list(names)
