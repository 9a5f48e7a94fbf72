"""Seed 002's printed table: our rows beside the seed's Table I, and the anchors."""

from __future__ import annotations

import math

from rich.table import Table

__all__ = ["results_table"]


def _of_oracle(row: dict) -> str:
    """``fraction_of_oracle`` and the oracle it is of, e.g. ``0.956 of 0.91``."""
    frac, oracle = row.get("fraction_of_oracle"), row.get("oracle_success_same_episodes")
    if oracle is None:
        return ""
    return f"{frac:.3f} of {oracle:.2f}" if frac is not None else f"- of {oracle:.2f}"


def results_table(results: dict) -> Table:
    """Our rows beside the seed's Table I numbers, and the anchors."""
    seed = {r["condition"]: r for r in results["seed_reported"]["table_i"]}
    anchors = {(a["stage"], a["condition"]): a for a in results["anchors"]}
    table = Table(title=f"Seed 002 ({results['size']} size): final test success; "
                        "seed's Table I beside (DDPG+HER, stage 3)")
    for col in ("algorithm", "stage", "condition", "seeds", "steps", "test mean",
                "max after conv.", "episodes to conv.", "random / textbook / oracle",
                "of oracle (same episodes)", "seed max / mean"):
        table.add_column(col)
    for r in results["results"]:
        a = anchors.get((r["stage"], r["condition"]))
        s = seed.get(r["condition"]) if (r["algorithm"], r["stage"]) == ("ddpg_her", 3) else None
        table.add_row(r["algorithm"], str(r["stage"]), r["condition"], str(r["seeds"]),
                      str(r["timesteps"]), f"{r['test_success_mean']:.2f}",
                      f"{r['test_success_max']:.2f}", f"{r['episodes_to_converge']:.0f}",
                      f"{a['random_success']:.2f} / {a.get('textbook_success', math.nan):.2f}"
                      f" / {a['oracle_success']:.2f}" if a else "",
                      _of_oracle(r),
                      f"{s['test_success_max']:.3f} / {s['test_success_mean']:.3f}" if s else "")
    for r in results["eeg"]["rows"]:
        label = "env reward" if r["eeg_model"] is None else \
            f"EEG {r['eeg_model']} acc {r['eeg_accuracy']:.2f}"
        table.add_row(f"{r['algorithm']} ({label})", str(r["stage"]), r["condition"],
                      str(r["seeds"]), str(r["timesteps"]), f"{r['test_success_mean']:.2f}",
                      f"{r['test_success_max']:.2f}", f"{r['episodes_to_converge']:.0f}", "",
                      _of_oracle(r), "")
    return table
