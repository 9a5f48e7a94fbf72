"""Seed 002's printed tables: our rows beside the seed's Table I, the anchors, the EEG rows.

Each fits 80 columns: short two-line headers, step counts in thousands, and what each
column means in the caption under the table (issue 25 item 4).
"""

from __future__ import annotations

import math

from rich import box
from rich.table import Table

__all__ = ["anchors_table", "eeg_table", "results_table"]

_CAPTION = ("runs: seeds x steps; test: final test success, mean over seeds; max: the "
            "best evaluation after convergence; conv.: episodes to converge; of oracle: "
            "test success over the physics oracle's replayed on the row's own final test "
            "episodes (oracle_success_same_episodes in seed002.json); seed: seed 002's "
            "Table I max/mean (DDPG+HER, stage 3)")


def _table(title: str, caption: str) -> Table:
    """A table without vertical rules: the columns' room goes to their values."""
    return Table(title=title, caption=caption, box=box.SIMPLE_HEAD, show_edge=False,
                 pad_edge=False, collapse_padding=True)


def _steps(n: int) -> str:
    """A step count in thousands where it is one (``250k``), else as it is."""
    return f"{n // 1000}k" if n >= 1000 and n % 1000 == 0 else str(n)


def _of_oracle(row: dict) -> str:
    """``fraction_of_oracle`` with three decimals, ``-`` when it is undefined."""
    if row.get("oracle_success_same_episodes") is None:
        return ""
    frac = row.get("fraction_of_oracle")
    return "-" if frac is None else f"{frac:.3f}"


def _folded(name: str, width: int = 11) -> str:
    """An algorithm's name on lines of at most ``width`` characters, broken after its
    underscores (``ddpg_her_`` / ``seed_`` / ``reward_`` / ``ball_moved``): the whole name is
    kept, and the table keeps its 80 columns. A part longer than ``width`` stays whole."""
    lines: list[str] = []
    for part in name.replace("_", "_\n").split("\n"):
        if lines and len(lines[-1]) + len(part) <= width:
            lines[-1] += part
        else:
            lines.append(part)
    return "\n".join(lines)


def _cells(row: dict) -> list[str]:
    return [str(row["stage"]), row["condition"], f"{row['seeds']}x{_steps(row['timesteps'])}",
            f"{row['test_success_mean']:.2f}", f"{row['test_success_max']:.2f}",
            f"{row['episodes_to_converge']:.0f}", _of_oracle(row)]


_HEADERS = ("st.", "condition", "runs", "test", "max", "conv.", "of\noracle")


def results_table(results: dict) -> Table:
    """Our rows (environment reward) beside the seed's Table I numbers."""
    seed = {r["condition"]: r for r in results["seed_reported"]["table_i"]}
    table = _table(f"Seed 002 ({results['size']} size): final test success, seed 002's "
                   "Table I beside", _CAPTION)
    for column in ("algorithm", *_HEADERS, "seed\nmax/mean"):
        table.add_column(column, no_wrap=True)
    for r in results["results"]:
        s = seed.get(r["condition"]) if (r["algorithm"], r["stage"]) == ("ddpg_her", 3) else None
        table.add_row(_folded(r["algorithm"]), *_cells(r),
                      f"{s['test_success_max']:.3f}/{s['test_success_mean']:.3f}" if s else "")
    return table


def anchors_table(results: dict) -> Table:
    """The success of a random policy, the textbook shot and the oracle, per stage and scene."""
    table = _table("Anchors: success without learning, on starts of their own",
                   "textbook: the shot sized by the textbook stopping distance; "
                   "oracle: that shot refined by a physics search (replayed on each "
                   "row's final test episodes, it is the yardstick of 'of oracle')")
    for column in ("stage", "condition", "random", "textbook", "oracle"):
        table.add_column(column, no_wrap=True)
    for a in results["anchors"]:
        table.add_row(str(a["stage"]), a["condition"], f"{a['random_success']:.2f}",
                      f"{a.get('textbook_success', math.nan):.2f}", f"{a['oracle_success']:.2f}")
    return table


def eeg_table(results: dict) -> Table | None:
    """The runs learnt from a decoded EEG reward beside the environment's (None without)."""
    rows = results["eeg"]["rows"]
    if not rows:
        return None
    table = _table("Learnt from a decoded EEG reward (env: the environment's reward)",
                   "reward: the EEG reward model and the decoder's accuracy; the other "
                   "columns as in the first table")
    for column in ("algorithm", "reward", *_HEADERS):
        table.add_column(column, no_wrap=True)
    for r in rows:
        # the model over its accuracy: the columns keep 80 with the default condition
        reward = "env" if r["eeg_model"] is None else f"{r['eeg_model']}\n{r['eeg_accuracy']:.2f}"
        table.add_row(_folded(r["algorithm"]), reward, *_cells(r))
    return table
