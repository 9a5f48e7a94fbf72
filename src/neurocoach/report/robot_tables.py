"""``neurocoach robot evaluate``'s printed table: the Jaco per state beside seed 000's Table V."""

from __future__ import annotations

from rich.table import Table

__all__ = ["by_state_table"]


def by_state_table(results: dict) -> Table:
    """Per state: the Jaco's success and precision in MuJoCo, beside the seed's Table V.

    Fits 80 columns: bins as ``low..high`` degrees, two-line headers, an unreachable
    state marked ``*`` and named in the caption.
    """
    table = Table(title="Jaco in MuJoCo: ball in the box per state (seed 000 Table V beside)",
                  caption="tilt and pan bins in degrees, [low, high); * the planned release "
                          "is out of the Jaco's reach: its throws count as failures")
    for column in ("state", "ft", "tilt", "pan", "robot", "<=6 in", "experts",
                   "seed\nrobot", "seed\nhuman"):
        table.add_column(column, no_wrap=True)
    reported = {r["state"]: r for r in results["seed_reported"]["robot"]["by_state"]}
    for row in results["by_state"]:
        seed = reported[row["state"]]
        expert = row["expert_success_rate"]
        table.add_row(
            str(row["state"]), str(row["distance_ft"]),
            "{:.0f}..{:.0f}".format(*row["tilt_deg"]), "{:.0f}..{:.0f}".format(*row["pan_deg"]),
            f"{row['success_rate']:.2f}" + (" *" if row["unreachable"] else ""),
            f"{row['within_6in']:.2f}", f"{expert:.2f}",
            f"{seed['robot_success']:.2f}", f"{seed['human_success']:.2f}")
    return table
