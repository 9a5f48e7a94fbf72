"""Seed 000's published figures, transcribed for side-by-side tables.

These are the paper's numbers, never ours: results files keep them under
``seed_reported``. Percentages are converted to fractions.

Table V's extracted text prints the distance labels on misaligned rows; its 36 rows are
read in their printed order, nine per distance (4, 5, 6, 7 ft), each nine ordered tilt
fastest, pan slowest, which is the order every distance block lists its (tilt, pan) bins.

Table V's column, "Average % Success of throw / Ball entering the box, guided by Robot
(Human Trainer)", is read as its title says (:data:`TABLE_V_READING`).
"""

from __future__ import annotations

#: Which of Table V's possible readings we take, and why (issue 24 item 5).
TABLE_V_READING = (
    "Table V's column is read as its title and header say: the share of throws entering "
    "the box (through the ring), the robot's, with the human trainer's in parentheses; it "
    "is compared with our success_rate. Its robot column averages 81.7 %, which is the "
    "text's 'within 6 inches 81 %' and not its '78 % ... placed inside the box': the text "
    "and the table disagree, and we keep the text's two numbers apart "
    "(success_rate_text, within_6in_text) rather than guess which the table holds."
)

# Table V: (robot, human trainer) success per state, in printed order.
_TABLE_V = [
    (93, 90), (93, 90), (92, 93), (91, 87), (92, 91), (90, 87), (88, 86), (87, 83), (85, 84),
    (86, 83), (87, 86), (85, 87), (84, 83), (86, 82), (83, 87), (84, 81), (87, 85), (82, 81),
    (81, 80), (83, 82), (80, 85), (79, 76), (78, 77), (73, 74), (76, 71), (75, 70), (76, 75),
    (75, 60), (77, 73), (75, 74), (73, 76), (72, 68), (75, 69), (74, 73), (72, 75), (73, 71),
]


def table_v_by_state() -> list[dict[str, float | int]]:
    """Table V as 36 rows in our state order ``(distance*3 + tilt)*3 + pan``."""
    rows = []
    for printed, (robot, human) in enumerate(_TABLE_V):
        distance, within = divmod(printed, 9)
        pan, tilt = divmod(within, 3)
        rows.append({"state": (distance * 3 + tilt) * 3 + pan,
                     "robot_success": robot / 100, "human_success": human / 100})
    return sorted(rows, key=lambda r: r["state"])


SEED_REPORTED: dict = {
    "source": "seed 000 (EEG-induced autonomous game-teaching to a robot arm), Tables II, "
              "IV, V, VI and section IV.B; fractions",
    "detectors": {
        "erd": {"accuracy": 0.9615, "sensitivity": 0.96, "specificity": 0.85,
                "pair": "db4 wavelet + RBF SVM (Table II, III(a))"},
        "errp": {"accuracy": 0.9678, "sensitivity": 0.89, "specificity": 0.97,
                 "pair": "AAR(7) + polynomial SVM (Table II, III(b))"},
    },
    "teaching": {"expert_error_rate": 0.58, "expert_error_rate_sd": 0.06},
    "robot": {"success_rate_text": 0.78, "within_6in_text": 0.81,
              "by_state": table_v_by_state(),
              "table_v_reading": TABLE_V_READING,
              "fig7": {"bin": {"tilt_deg": [0.0, 10.0], "pan_deg": [-15.0, 0.0]},
                       "values_printed": False,
                       "note": "Fig. 7 (within 6, 8 and 10 in against distance, this bin) "
                               "is drawn in the paper without its values in the text; the "
                               "text gives 81 % within 6 in over all states"}},
    "coaching": {
        "by_distance": {
            "4": {"robot_within_6in": 0.92, "human_within_6in": 0.91},
            "5": {"robot_within_6in": 0.86, "human_within_6in": 0.82},
            "6": {"robot_within_6in": 0.79, "human_within_6in": 0.76},
            "7": {"robot_within_6in": 0.75, "human_within_6in": 0.69},
        },
        "bin": "tilt [0, 10) deg, pan [-15, 0) deg (Table VI)",
    },
}
