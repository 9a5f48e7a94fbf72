"""Seed 000's results, computed from the run store alone (the trials are the truth)."""

from __future__ import annotations

from collections import defaultdict
from typing import Any

import numpy as np

from neurocoach.store.run_store import RunStore
from neurocoach.world.ring_throw import DISTANCES_FT, N_STATES, state_description

INCH_M = 0.0254
THRESHOLDS_IN = (6, 8, 10)
TABLE_VI_BIN = (0, 0)  # (tilt bin, pan bin): tilt [0, 10) deg, pan [-15, 0) deg


def _within(misses: list[float | None], inches: float) -> float:
    """Share of throws whose ball landed within ``inches`` of the target (None = no throw)."""
    if not misses:
        return float("nan")
    m = np.array([np.inf if v is None else v for v in misses], dtype=float)
    return float(np.mean(m <= inches * INCH_M))


def _rate(values: list[bool]) -> float:
    return float(np.mean(values)) if values else float("nan")


def fig7_summary(by_state: list[dict[str, Any]]) -> dict[str, Any]:
    """The values seed 000's Fig. 7 plots: one bin's robot throws within 6, 8 and 10 in.

    Fig. 7 is the bin tilt [0, 10) deg, pan [-15, 0) deg (:data:`TABLE_VI_BIN`) at each
    distance. The mean over a distance's nine bins is kept beside it
    (``all_bins_by_distance``), the second panel of ``robot_precision_by_distance.png``.

    Parameters
    ----------
    by_state : list of dict
        Rows with ``state`` and ``within_{6,8,10}in`` (fractions; NaN where the state had
        no throw), as ``robot.by_state``.

    Returns
    -------
    dict
        ``bin`` (``tilt_deg``, ``pan_deg``), ``by_distance`` and ``all_bins_by_distance``:
        ``{"4": {"within_6in": ..., "within_8in": ..., "within_10in": ...}, ...}``.
    """
    in_bin: dict[str, dict[str, float]] = {}
    all_bins: dict[str, dict[str, float]] = {}
    for i, ft in enumerate(DISTANCES_FT):
        rows = [r for r in by_state if r["state"] // 9 == i]
        picked = [r for r in rows if divmod(r["state"] % 9, 3) == TABLE_VI_BIN]
        key = str(ft)
        in_bin[key], all_bins[key] = {}, {}
        for inches in THRESHOLDS_IN:
            name = f"within_{inches}in"
            in_bin[key][name] = float(picked[0][name]) if picked else float("nan")
            values = [r[name] for r in rows if np.isfinite(r[name])]
            all_bins[key][name] = float(np.mean(values)) if values else float("nan")
    description = state_description(0)
    return {"bin": {"tilt_deg": list(description["tilt_deg"]),
                    "pan_deg": list(description["pan_deg"])},
            "by_distance": in_bin, "all_bins_by_distance": all_bins}


def summarise(store: RunStore, run_id: int, detector_metrics: dict[str, Any],
              plan: np.ndarray, n_visited_cells: int, n_actions: int) -> dict[str, Any]:
    """Return the ``teaching``, ``robot``, ``coaching`` and ``detectors`` sections."""
    teaching = defaultdict(list)
    used, agree, n_teaching = 0, 0, 0
    for _, trial in store.iter_trials(run_id, "teaching"):
        teaching[trial.state].append(trial.success)
        n_teaching += 1
        if trial.reward is not None:
            used += 1
            agree += int((trial.reward > 0) == trial.success)
    robot_success = defaultdict(list)
    robot_miss = defaultdict(list)
    for _, trial in store.iter_trials(run_id, "test"):
        robot_success[trial.state].append(trial.success)
        robot_miss[trial.state].append(trial.miss_radial_m)

    by_state = []
    for s in range(N_STATES):
        d = state_description(s)
        row = {
            "state": s, "distance_ft": d["distance_ft"], "tilt_deg": list(d["tilt_deg"]),
            "pan_deg": list(d["pan_deg"]), "action": int(plan[s]),
            "success_rate": _rate(robot_success[s]),
        }
        for inches in THRESHOLDS_IN:
            row[f"within_{inches}in"] = _within(robot_miss[s], inches)
        row["expert_success_rate"] = _rate(teaching[s])
        by_state.append(row)
    all_robot = [v for s in range(N_STATES) for v in robot_success[s]]
    all_miss = [v for s in range(N_STATES) for v in robot_miss[s]]
    robot = {"success_rate": _rate(all_robot), "n_throws": len(all_robot),
             "n_states_without_plan": int(np.sum(plan < 0))}
    for inches in THRESHOLDS_IN:
        robot[f"within_{inches}in"] = _within(all_miss, inches)
    robot["by_state"] = by_state
    robot["fig7"] = fig7_summary(by_state)

    return {
        "detectors": detector_metrics,
        "teaching": {
            "expert_success_rate": _rate([v for s in teaching for v in teaching[s]]),
            "n_trials": n_teaching,
            "used_fraction": used / n_teaching if n_teaching else float("nan"),
            "decoded_outcome_accuracy": agree / used if used else float("nan"),
            "n_visited_cells": int(n_visited_cells),
            "n_actions": int(n_actions),
        },
        "robot": robot,
        "coaching": coaching_summary(store, run_id),
    }


def coaching_summary(store: RunStore, run_id: int) -> dict[str, Any]:
    """Table VI from the run's ``coaching-robot`` and ``coaching-human`` sessions."""
    out: dict[str, Any] = {}
    per_distance: dict[str, dict[str, Any]] = {}
    all_bins: dict[str, dict[str, Any]] = {}
    for condition in ("robot", "human"):
        success, bin_miss, dist_miss = [], defaultdict(list), defaultdict(list)
        for _, trial in store.iter_trials(run_id, f"coaching-{condition}"):
            success.append(trial.success)
            distance_idx, within = divmod(trial.state, 9)
            tilt_idx, pan_idx = divmod(within, 3)
            dist_miss[distance_idx].append(trial.miss_radial_m)
            if (tilt_idx, pan_idx) == TABLE_VI_BIN:
                bin_miss[distance_idx].append(trial.miss_radial_m)
        out[f"{condition}_coached_success"] = _rate(success)
        out[f"{condition}_coached_within_6in"] = _within(
            [m for v in dist_miss.values() for m in v], 6)
        for i, ft in enumerate(DISTANCES_FT):
            key = str(ft)
            per_distance.setdefault(key, {})[f"{condition}_within_6in"] = _within(bin_miss[i], 6)
            per_distance[key][f"n_{condition}_throws"] = len(bin_miss[i])
            all_bins.setdefault(key, {})[f"{condition}_within_6in"] = _within(dist_miss[i], 6)
    out["by_distance"] = per_distance
    out["by_distance_bin"] = "tilt [0, 10) deg, pan [-15, 0) deg, as the seed's Table VI"
    out["by_distance_all_bins"] = all_bins
    return out
