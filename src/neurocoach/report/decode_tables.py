"""``neurocoach decode benchmark``'s printed tables: every decoder's accuracy, the seed's beside.

One table per participant and detector, each 80 columns wide at most: the features are
keyed ``F1``, ``F2``... in the table and named in full in its caption.
"""

from __future__ import annotations

import numpy as np
from rich.table import Table

__all__ = ["benchmark_tables", "seed_accuracy", "seed_value", "SIMULATED_NOTE"]

#: Printed under the tables of a run on simulated data.
SIMULATED_NOTE = ("Simulated accuracies say nothing about real data until real data is run "
                  "(--data DIR).")


def seed_accuracy(paradigm: str, reported: dict, row: dict) -> float | None:
    """The seed's published accuracy for a benchmark row, where the seed printed one.

    Seed 000: Table II's cell for the row's classifier, detector and feature. Seed 001:
    the mean diagonal of the participant's Table I-II confusion, beside its five-class
    AdaBoost row. None elsewhere.
    """
    if paradigm == "seed000" and row.get("source") == "seed000 Table II pair":
        key = row["classifier"].split(" ")[0]
        key = "svm" if key.startswith("svm") else key
        return reported["table_ii"].get(key, {}).get(row["detector"], {}).get(row["feature"])
    if paradigm == "seed001" and row.get("source") == "seed001 pair" \
            and row["detector"] == "errp5":
        m = reported["confusion"].get(row.get("participant", "")[:2])
        return float(np.mean(np.diag(m))) if m else None
    return None


def seed_value(result: dict, row: dict) -> str:
    """:func:`seed_accuracy` printed in percent ("" where the seed printed none)."""
    v = seed_accuracy(result["paradigm"], result["seed_reported"], row)
    return "" if v is None else f"{100 * v:.2f}%"


def benchmark_tables(result: dict) -> list[Table]:
    """The benchmark's rows as rich tables, one per participant and detector.

    Parameters
    ----------
    result : dict
        What :func:`neurocoach.experiments.decode.benchmark.run_benchmark` returns
        (``benchmark.json``).
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for row in result["tables"]["classifiers"]:
        groups.setdefault((row.get("participant") or "pooled", row["detector"]), []).append(row)
    seed_note = {"seed000": "seed: seed 000 Table II",
                 "seed001": "seed: mean diagonal of seed 001 Tables I-II"}.get(
                     result["paradigm"], "")
    tables = []
    for (participant, detector), rows in groups.items():
        features = list(dict.fromkeys(r["feature"] for r in rows))
        keys = {f: f"F{i + 1}" for i, f in enumerate(features)}
        legend = "; ".join(f"{keys[f]}: {f}" for f in features)
        table = Table(title=f"{result['paradigm']} benchmark: {participant}, {detector}",
                      caption="; ".join(part for part in (legend, seed_note) if part))
        table.add_column("", no_wrap=True)
        table.add_column("classifier")
        for name in ("cv", "acc", "bal", "auc", "seed"):
            table.add_column(name, justify="left" if name == "cv" else "right", no_wrap=True)
        for r in rows:
            if r["accuracy"] is None:
                numbers = ["not fitted", "", ""]
                table.add_row(keys[r["feature"]], r["classifier"], r["cv"], *numbers, "")
                continue
            auc = "" if r["auc"] is None else f"{r['auc']:.2f}"
            table.add_row(keys[r["feature"]], r["classifier"], r["cv"],
                          f"{r['accuracy']:.2f}", f"{r['balanced_accuracy']:.2f}", auc,
                          seed_value(result, r))
        tables.append(table)
    return tables
