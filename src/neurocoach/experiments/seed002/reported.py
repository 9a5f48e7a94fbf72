"""Seed 002's published figures, transcribed for side-by-side tables.

These are the paper's numbers, never ours: results files keep them under
``seed_reported``. Percentages are converted to fractions. The seed reports them for
DDPG+HER at the final stage (Table I), measured "only for timesteps after the model's
convergence", with convergence in episodes; it does not define convergence.
"""

from __future__ import annotations

from typing import Any

__all__ = ["SEED002_REPORTED", "table_i_reported"]

# Table I: (ball weight g, friction, max success %, mean success %, convergence episodes).
_TABLE_I = [
    (275, 0.1, 89.2, 69.7, 833),
    (275, 0.4, 92.7, 75.7, 1100),
    (275, 0.7, 92.5, 72.4, 1300),
    (275, 1.0, 66.0, 53.4, 1460),
    (920, 0.1, 84.2, 69.4, 1200),
    (920, 0.4, 78.3, 66.6, 1553),
    (920, 0.7, 70.8, 54.3, 1670),
    (920, 1.0, 64.2, 52.6, 1580),
]

#: The seed's ball weights mapped to our ball sets (275 g: boccia, 920 g: bocce).
_BALL_OF_WEIGHT = {275: "boccia", 920: "bocce"}


def table_i_reported() -> list[dict[str, Any]]:
    """Table I as rows keyed like our conditions (``"boccia:0.4"``)."""
    return [{"condition": f"{_BALL_OF_WEIGHT[w]}:{f}", "ball": _BALL_OF_WEIGHT[w],
             "ball_weight_g": w, "friction": f, "test_success_max": round(mx / 100, 4),
             "test_success_mean": round(mn / 100, 4), "episodes_to_converge": ep}
            for w, f, mx, mn, ep in _TABLE_I]


SEED002_REPORTED: dict[str, Any] = {
    "source": "seed 002, Section V, Table I and text; fractions of the printed percentages",
    "table_i": table_i_reported(),
    "best": {"condition": "boccia:0.4", "test_success_max": 0.927,
             "test_success_mean": 0.757,
             "text": "maximum success rate of 92.7% and mean of 75.7% for the best case"},
    "budget": {"total_timesteps": 250_000, "epochs": 80, "cpu_cores": 12, "seeds": 3,
               "text": "80 epochs, equivalent to 250k training steps; three random seeds"},
    "fig3_mean_reward": {
        "ppo": {"stage1": -50, "stage2": -30, "stage3": -50,
                "text": "stuck at nearly -50 for stages 1 and 3 and -30 for stage 2"},
        "ddpg": {"stage1": None, "stage2": -30, "stage3": -50,
                 "text": "starts to increase reward after 250k eps for the first stage, "
                         "but does not converge; stuck at -30 and -50 in stages 2, 3"},
        "ddpg_her": {"stage1": -10, "stage2": -14, "stage3": -44,
                     "text": "mean stable rewards of -10, -14 and -44"},
    },
    "ddpg_her_success": {
        "stage1": {"train": 0.7, "test": 1.0,
                   "text": "mean train and test success of 0.7 and 1 from the beginning; "
                           "100% in less than 20 episodes"},
        "stage2": {"train": 0.8, "test": 1.0,
                   "text": "0.8 for training and 1 for testing; 500 episodes to 100%"},
        "stage3": {"train_max": 0.2, "test_max": 0.84,
                   "text": "no higher than 0.2 train and 0.84 test; 84.2% max in 600 test "
                           "episodes; test variance 0.2 max and 0.02 min after converging"},
    },
    "conclusions": {"boccia_max": 0.927, "bocce_max": 0.842},
}
