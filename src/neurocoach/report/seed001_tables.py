"""Seed 001's printed tables: learners beside the seed's Table III-IV, confusion matrices, goals."""

from __future__ import annotations

from rich.table import Table

__all__ = ["confusion_table", "goal_lines", "learner_table", "replay_table", "short_name"]


def short_name(name: str) -> str:
    """A learner's printed name: ``target_adaptive_info_fixed`` -> ``info_fixed``."""
    return name.removeprefix("target_").removeprefix("adaptive_")


def learner_table(results: dict, path: str) -> Table:
    """Per participant and learner: found share (95 % CI) and steps, beside the seed's.

    ``path`` is ``"replay"`` or ``"simulation"``; the participant's ``new_learner``
    (picked on calibration-only worlds) is starred. Fits 80 columns: the runs and the
    seed's numbers go in the caption.
    """
    title = ("Seed 001 replay of Tables III-IV (learners know Tables I-II only)"
             if path == "replay" else
             "Seed 001 on simulated observers (learners know the simulated calibration only)")
    reported = results["seed_reported"]["q_learning"]
    parts = results[path]["participants"]
    runs = sorted({r["runs"] for part in parts.values() for r in part["learners"].values()})
    caption = (f"{'/'.join(map(str, runs))} runs per learner; * the participant's new "
               "learner; info_* and thompson_*: target_adaptive_<actions>_<grid>")
    if path == "replay":
        caption += "; seed 001 reports Q-learning " + ", ".join(
            f"{p} {reported[p]['success_share']:.0%} in ~{reported[p]['steps']} steps"
            for p in parts if p in reported)
    table = Table(title=title, caption=caption)
    table.add_column("", no_wrap=True)
    table.add_column("learner", no_wrap=True)
    for column in ("found [95 % CI]", "median steps\n[95 % CI]"):
        table.add_column(column, no_wrap=True)
    for p, part in parts.items():
        for name, r in part["learners"].items():
            star = " *" if name == part.get("new_learner") else ""
            lo, hi = r["median_steps_ci95"]
            table.add_row(p, short_name(name) + star,
                          f"{r['success_share']:.3f} [{r['success_ci95'][0]:.3f}, "
                          f"{r['success_ci95'][1]:.3f}]",
                          f"{r['median_steps']:.0f} [{lo:.0f}, {hi:.0f}]")
    return table


def replay_table(results: dict) -> Table:
    """The replay's learner table (see :func:`learner_table`)."""
    return learner_table(results, "replay")


def confusion_table(title: str, matrix: list[list[float]], rows: list[str],
                    columns: list[str]) -> Table:
    """A 5x5 matrix of fractions printed in percent."""
    table = Table(title=title)
    table.add_column("")
    for c in columns:
        table.add_column(c)
    for name, row in zip(rows, matrix, strict=True):
        table.add_row(name, *(f"{100 * v:.1f}" for v in row))
    return table


def goal_lines(results: dict, path: str) -> list[str]:
    """One line per participant: the issue's goal for the new learner, met or not."""
    lines = []
    for p, part in results[path]["participants"].items():
        goal = part.get("goal")
        if goal:
            lines.append(f"{path} {p}: new learner {goal['learner']} ({goal['test']}): "
                         f"{'met' if goal['met'] else 'NOT met'}")
    return lines
