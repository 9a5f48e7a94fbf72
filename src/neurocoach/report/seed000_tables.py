"""The printed tables of a seed-000 run: ours beside the seed's published figures."""

from __future__ import annotations

from typing import Any

from rich.table import Table

#: The detectors' short names in the printed table, and what each is (the table's legend).
DETECTOR_LABELS = {
    ("paper", "erd"): ("paper ERD/ERS", "db4 energy % + RBF SVM"),
    ("paper", "errp"): ("paper ErrP", "AAR(7) 8-30 Hz + poly SVM (g 1/n)"),
    ("ours", "erd"): ("ours ERD/ERS", "db4 log energy + RBF SVM"),
    ("ours", "errp"): ("ours ErrP", "1-10 Hz waveform + shrinkage LDA"),
}


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f}%"


def _pct0(value: float | None) -> str:
    """A percentage without decimals, for the wide tables (36 rows of 9 columns)."""
    return "-" if value is None else f"{100 * value:.0f}%"


def _bin(edges) -> str:
    return "{:.0f}..{:.0f}".format(*edges)


def detector_table(results: dict[str, Any]) -> Table:
    used = results["detectors"]["erd"]["pair"]
    legend = "; ".join(f"{short}: {what}" for short, what in DETECTOR_LABELS.values())
    table = Table(title="Detectors, 5-fold cross-validated on the calibration set "
                        f"(the loop uses pair '{used}'; seed 000 Tables II and IV)",
                  caption=legend)
    for col in ("detector", "acc.", "sens.", "spec.", "seed\nacc.", "seed\nsens.",
                "seed\nspec."):
        table.add_column(col, justify="right" if col != "detector" else "left",
                         no_wrap=True)
    for (pair, name), (label, _) in DETECTOR_LABELS.items():
        ours = results["detectors"]["pairs"][pair][name]
        seed = results["seed_reported"]["detectors"][name]
        table.add_row(label, _pct(ours["accuracy"]), _pct(ours["sensitivity"]),
                      _pct(ours["specificity"]), _pct(seed["accuracy"]),
                      _pct(seed["sensitivity"]), _pct(seed["specificity"]))
    return table


def state_table(results: dict[str, Any]) -> Table:
    table = Table(title="Success per state: robot test and experts (seed 000 Table V)",
                  caption='tilt and pan bins in degrees, [low, high); robot, 6" and 10": '
                          "the robot through the ring and within 6 and 10 inches; "
                          "experts: through the ring while teaching")
    for col in ("dist", "tilt", "pan", "robot", '6"', '10"', "experts", "seed\nrobot",
                "seed\nhuman"):
        table.add_column(col, justify="right", no_wrap=True)
    reported = results["seed_reported"]["robot"]["by_state"]
    for row, seed in zip(results["robot"]["by_state"], reported):
        table.add_row(
            f"{row['distance_ft']}'", _bin(row["tilt_deg"]), _bin(row["pan_deg"]),
            _pct0(row["success_rate"]), _pct0(row["within_6in"]), _pct0(row["within_10in"]),
            _pct0(row["expert_success_rate"]), _pct0(seed["robot_success"]),
            _pct0(seed["human_success"]),
        )
    return table


def coaching_table(results: dict[str, Any]) -> Table:
    coaching = results["coaching"]
    table = Table(title='Children within 6" of the target (seed 000 Table VI)',
                  caption="robot / human: coached by the robot or a human, in Table VI's bin "
                          "(tilt 0..10, pan -15..0 deg); all: over every bin")
    for col in ("dist", "robot", "human", "all:\nrobot", "all:\nhuman", "seed\nrobot",
                "seed\nhuman"):
        table.add_column(col, justify="right", no_wrap=True)
    seed = results["seed_reported"]["coaching"]["by_distance"]
    for d, row in coaching["by_distance"].items():
        every = coaching["by_distance_all_bins"][d]
        table.add_row(f"{d} ft", _pct(row["robot_within_6in"]), _pct(row["human_within_6in"]),
                      _pct(every["robot_within_6in"]), _pct(every["human_within_6in"]),
                      _pct(seed[d]["robot_within_6in"]), _pct(seed[d]["human_within_6in"]))
    return table


def summary_table(results: dict[str, Any]) -> Table:
    t, r, c = results["teaching"], results["robot"], results["coaching"]
    seed = results["seed_reported"]
    table = Table(title="The loop in numbers")
    table.add_column("measure")
    table.add_column("ours", justify="right")
    table.add_column("seed 000 (reported)", justify="right")
    table.add_row("expert throws through the ring", _pct(t["expert_success_rate"]),
                  _pct(1 - seed["teaching"]["expert_error_rate"]))
    table.add_row("online trials used (ERD/ERS detected)", _pct(t["used_fraction"]), "-")
    table.add_row("decoded outcome = true outcome", _pct(t["decoded_outcome_accuracy"]), "-")
    table.add_row("robot throws through the ring", _pct(r["success_rate"]),
                  _pct(seed["robot"]["success_rate_text"]))
    table.add_row('robot throws within 6"', _pct(r["within_6in"]),
                  _pct(seed["robot"]["within_6in_text"]))
    table.add_row("children coached by the robot: through", _pct(c["robot_coached_success"]),
                  "-")
    table.add_row("children coached by a human: through", _pct(c["human_coached_success"]),
                  "-")
    return table


def all_tables(results: dict[str, Any]) -> list[Table]:
    return [detector_table(results), state_table(results), coaching_table(results),
            summary_table(results)]
