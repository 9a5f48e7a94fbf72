"""The learner comparison's printed tables (``neurocoach learn compare``)."""

from __future__ import annotations

from rich.table import Table

__all__ = ["eeg_table", "summary_table"]


def summary_table(results: dict, accuracy: float = 0.9, budget: int = 50) -> Table:
    """The rows at one decoder accuracy and budget, best first, as a rich table."""
    table = Table(title=f"Planned throw's success / oracle's, decoder accuracy {accuracy}, "
                        f"{budget} trials per state")
    for column in ("learner", "oracle ratio", "95 % CI", "runs"):
        table.add_column(column)
    rows = [r for r in results["results"]
            if r["decoder_accuracy"] == accuracy and r["budget"] == budget
            and r.get("channel", "binary") == "binary"]
    for r in sorted(rows, key=lambda r: -r["oracle_ratio"]):
        table.add_row(r["learner"], f"{r['oracle_ratio']:.3f}",
                      f"[{r['ci95'][0]:.3f}, {r['ci95'][1]:.3f}]", str(r["runs"]))
    return table


def eeg_table(results: dict, budget: int = 50) -> Table | None:
    """The EEG channel's rows at one budget, best first (None without them)."""
    rows = [r for r in results["results"] if r.get("channel") == "eeg" and r["budget"] == budget]
    if not rows:
        return None
    m = results["channels"]["eeg"]["measured"]
    table = Table(title=f"Simulated EEG and detectors (balanced accuracy "
                        f"{m['balanced_accuracy']:.3f}, ErrP sensitivity "
                        f"{m['errp_sensitivity']:.3f}, specificity {m['errp_specificity']:.3f}, "
                        f"trials used {m['used_share_success']:.2f}/{m['used_share_failure']:.2f}),"
                        f" {budget} trials per state")
    for column in ("learner", "oracle ratio", "95 % CI", "runs"):
        table.add_column(column)
    for r in sorted(rows, key=lambda r: -r["oracle_ratio"]):
        table.add_row(r["learner"], f"{r['oracle_ratio']:.3f}",
                      f"[{r['ci95'][0]:.3f}, {r['ci95'][1]:.3f}]", str(r["runs"]))
    return table
