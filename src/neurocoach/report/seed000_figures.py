"""Figures of a seed-000 run, drawn from its results (PNG, matplotlib's Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from neurocoach.learn.automaton import LearningAutomaton  # noqa: E402
from neurocoach.world.ring_throw import state_description  # noqa: E402

DISTANCES = ("4", "5", "6", "7")


def _value(v: float | None) -> float:
    """A share to draw: NaN (no bar) where nothing was measured, not a 0 % bar."""
    return float("nan") if v is None else float(v)


def _robot_by_state(rows: list[dict[str, Any]], reported: list[dict[str, Any]], path: Path,
                    robot: str) -> None:
    """Success per state: ours, the experts', and seed 000's Table V robot column.

    The x axis names every state: its distance, tilt bin and pan bin (degrees); the
    legend sits above the bars.
    """
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(13, 4.8))
    ax.bar(x - 0.2, [_value(r["success_rate"]) for r in rows], 0.4, label=f"{robot} (ours)")
    ax.bar(x + 0.2, [_value(r["expert_success_rate"]) for r in rows], 0.4,
           label="experts while teaching (ours)")
    seed = {r["state"]: r for r in reported}  # a run may test some states only
    ax.plot(x, [seed[r["state"]]["robot_success"] for r in rows], "k_", markersize=9, mew=2,
            label="robot, seed 000 Table V (reported)")
    labels = [f"{r['distance_ft']}ft t{r['tilt_deg'][0]:.0f}-{r['tilt_deg'][1]:.0f}\n"
              f"p{r['pan_deg'][0]:.0f}..{r['pan_deg'][1]:.0f}" for r in rows]
    ax.set_xticks(x, labels, fontsize=6, rotation=90)
    for boundary in range(1, len(rows)):  # one block of (up to) nine bins per distance
        if rows[boundary]["distance_ft"] != rows[boundary - 1]["distance_ft"]:
            ax.axvline(boundary - 0.5, color="0.6", lw=0.8)
    ax.set_xlim(-0.7, len(rows) - 0.3)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("state: box distance (ft), tilt bin t and pan bin p (deg)")
    ax.set_ylabel("share of throws through the ring")
    ax.set_title(f"Success per state, {robot} ({len(rows)} states: distance, tilt bin, "
                 "pan bin)", fontsize=10)
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(0.0, 1.06), ncol=3,
              frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _precision_by_distance(fig7: dict[str, Any], seed_within_6in: float, path: Path,
                           robot: str) -> None:
    """Seed 000's Fig. 7: its bin on the left, the mean over each distance's nine bins right.

    The paper prints no values for Fig. 7; its text's 81 % within 6 in (all states) is
    drawn as the seed's reference line on both panels.
    """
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
            ax.plot(np.arange(len(DISTANCES)), values, marker=marker,
                    label=f'ours, within {inches}"', clip_on=False)
        ax.set_xticks(np.arange(len(DISTANCES)), DISTANCES)
        ax.axhline(seed_within_6in, color="k", linestyle="--", linewidth=1,
                   label='seed 000 text: within 6", all states')
        ax.set_xlabel("distance of the box (ft)")
        ax.set_title(title, fontsize=9)
        ax.set_ylim(0, 1.02)
    axes[0].set_ylabel("share of robot throws")
    axes[1].legend(fontsize=8, loc="lower left")
    fig.suptitle(f"Precision of the {robot} (seed 000 Fig. 7; the paper prints no values "
                 "for it)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _coaching(coaching: dict[str, Any], seed: dict[str, Any], path: Path, robot: str) -> None:
    """Table VI: children within 6 in per distance, robot- and human-coached, the seed's beside."""
    ours = coaching["by_distance_all_bins"]
    x = np.arange(len(DISTANCES))
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.bar(x - 0.2, [_value(ours[d]["robot_within_6in"]) for d in DISTANCES], 0.4,
           label=f"coached by the {robot} (ours)")
    ax.bar(x + 0.2, [_value(ours[d]["human_within_6in"]) for d in DISTANCES], 0.4,
           label="coached by a human (ours)")
    ax.plot(x - 0.2, [seed[d]["robot_within_6in"] for d in DISTANCES], "k_", markersize=14,
            label="seed 000 Table VI (reported)")
    ax.plot(x + 0.2, [seed[d]["human_within_6in"] for d in DISTANCES], "k_", markersize=14)
    ax.set_xticks(x, [f"{d} ft" for d in DISTANCES])
    ax.set_ylim(0, 1)
    ax.set_ylabel('children\'s throws within 6"')
    ax.set_title(f"Coaching: {robot} vs human demonstrator\n(ours: all 9 pan-tilt bins; "
                 "seed: tilt [0,10), pan [-15,0))", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _sapm(sapm: LearningAutomaton, experts: list[LearningAutomaton], path: Path) -> None:
    """The averaged SAPM's top actions in three states, and each expert's peak probability."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    n_top = 20
    for state in (0, 13, 35):
        d = state_description(state)
        row = np.sort(sapm.row(state))[::-1][:n_top]
        axes[0].plot(np.arange(1, n_top + 1), row, marker=".",
                     label=f"state {state}: {d['distance_ft']} ft, tilt "
                           f"{d['tilt_deg'][0]:.0f}-{d['tilt_deg'][1]:.0f}, pan "
                           f"{d['pan_deg'][0]:.0f}..{d['pan_deg'][1]:.0f} deg")
    axes[0].axhline(1.0 / sapm.n_actions, color="grey", lw=0.8, ls=":",
                    label=f"uniform over the {sapm.n_actions:,} actions (1/m)")
    axes[0].set_yscale("log")
    axes[0].set_xlabel("rank of the action in its state's row (1: most probable)")
    axes[0].set_ylabel("averaged SAPM probability")
    axes[0].set_title("Top actions of the averaged SAPM", fontsize=10)
    axes[0].legend(fontsize=7)
    best = [max(e.probability(s, e.best(s)) for s in range(e.n_states)) for e in experts]
    axes[1].bar(np.arange(1, len(experts) + 1), best)
    axes[1].set_xticks(np.arange(1, len(experts) + 1))
    axes[1].set_xlabel("expert")
    axes[1].set_ylabel("largest probability in any state")
    axes[1].set_title("Each expert's SAPM: its most confident cell", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def robot_figures(by_state: list[dict[str, Any]], robot: dict[str, Any],
                  coaching: dict[str, Any], seed_reported: dict[str, Any], run_dir: Path,
                  who: str = "robot") -> list[str]:
    """The robot test's and the coaching's figures, each with seed 000's values beside ours.

    Parameters
    ----------
    by_state : list of dict
        The 36 states' rows (``success_rate``, ``expert_success_rate``, bins).
    robot : dict
        The robot summary, with its ``fig7``.
    coaching : dict
        Table VI as :func:`~neurocoach.experiments.seed000.summary.coaching_summary` gives it.
    seed_reported : dict
        Seed 000's numbers: ``robot`` (Table V, the text's within 6 in) and ``coaching``.
    run_dir : Path
    who : str
        The robot's name in titles and legends (``"robot"``, ``"Jaco in MuJoCo"``).

    Returns
    -------
    list of str
        ``robot_by_state.png``, ``robot_precision_by_distance.png``,
        ``coaching_by_distance.png``.
    """
    names = {
        "robot_by_state.png": lambda p: _robot_by_state(
            by_state, seed_reported["robot"]["by_state"], p, who),
        "robot_precision_by_distance.png": lambda p: _precision_by_distance(
            robot["fig7"], seed_reported["robot"]["within_6in_text"], p, who),
        "coaching_by_distance.png": lambda p: _coaching(
            coaching, seed_reported["coaching"]["by_distance"], p, who),
    }
    for name, draw in names.items():
        draw(Path(run_dir) / name)
    return list(names)


def save_figures(results: dict[str, Any], sapm: LearningAutomaton,
                 experts: list[LearningAutomaton], run_dir: Path) -> list[str]:
    """Draw the run's figures into ``run_dir``; return their file names."""
    names = robot_figures(results["robot"]["by_state"], results["robot"], results["coaching"],
                          results["seed_reported"], run_dir)
    _sapm(sapm, experts, Path(run_dir) / "sapm.png")
    return names + ["sapm.png"]
