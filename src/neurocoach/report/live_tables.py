"""What ``neurocoach live run`` and ``live replay`` print at the end of a session."""

from __future__ import annotations

from collections import Counter
from typing import Any

__all__ = ["summary_lines"]


def _ms(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f} ms"


def summary_lines(result: dict[str, Any], replay: bool = False) -> list[str]:
    """A few lines: trials by phase and outcome, latency, faults, the learner's result.

    ``replay``: the result is a replay's, whose latency is its own (its player waits for
    its loop) and whose late trials are the original's; the latency line says so.
    """
    trials = result.get("trials", [])
    phases = Counter(t["phase"] for t in trials)
    excluded = Counter(t["reason"] for t in trials if t["excluded"])
    decided = Counter(t["decision"] for t in trials
                      if t["phase"] == "online" and not t["excluded"])
    lat = result.get("latency_ms", {})
    lines = [f"{result.get('paradigm')}: {phases.get('calibration', 0)} calibration and "
             f"{phases.get('online', 0)} online trials; decisions "
             + (", ".join(f"{k} {v}" for k, v in sorted(decided.items(), key=str)) or "none"),
             ("the replay's own latency (its playback waits for its loop; which trials were "
              "late is the original's): " if replay else
              "latency (window's last sample to the decision): ")
             + f"p50 {_ms(lat.get('p50'))}, "
             f"p99 {_ms(lat.get('p99'))}, max {_ms(lat.get('max'))} over {lat.get('n', 0)} "
             f"decisions; deadline {1e3 * result['config']['protocol']['deadline_s']:.0f} ms"]
    if excluded:
        lines.append("excluded: " + "; ".join(f"{n} x {reason}" for reason, n in
                                             excluded.most_common(5)))
    faults = Counter(f["kind"] for f in result.get("faults", []))
    if faults:
        lines.append("faults: " + ", ".join(f"{k} x{v}" for k, v in faults.most_common(8)))
    summary = result.get("summary") or {}
    if result.get("paradigm") == "seed000":
        agree = summary.get("decoded_equals_truth")
        lines.append(f"decoded outcome = the ball sensor's on "
                     f"{'-' if agree is None else f'{agree:.2f}'} of "
                     f"{summary.get('n_with_truth', 0)} online trials")
    else:
        lines.append(f"learner {summary.get('learner')}: committed to basket "
                     f"{summary.get('committed_basket')}; the observer chose "
                     f"{summary.get('chosen_basket')}")
    return lines
