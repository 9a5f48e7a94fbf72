"""``neurocoach decode benchmark``'s printed table: every decoder's accuracy, the seed's beside."""

from __future__ import annotations

import numpy as np

__all__ = ["table_lines"]



def table_lines(result: dict) -> list[str]:
    rep = result["seed_reported"]
    lines = [f"{'participant':<14}{'detector':<9}{'feature':<34}{'classifier':<22}{'cv':<11}"
             f"{'acc':>6}{'bal':>6}{'auc':>6}  seed"]
    for r in result["tables"]["classifiers"]:
        seed = ""
        if result["paradigm"] == "seed000" and r.get("source") == "seed000 Table II pair":
            key = r["classifier"].split(" ")[0]
            key = "svm" if key.startswith("svm") else key
            v = rep["table_ii"].get(key, {}).get(r["detector"], {}).get(r["feature"])
            seed = f"{100 * v:.2f} %" if v is not None else ""
        elif result["paradigm"] == "seed001" and r.get("source") == "seed001 pair" \
                and r["detector"] == "errp5":
            p = r.get("participant", "")[:2]
            m = rep["confusion"].get(p)
            seed = f"{100 * np.mean(np.diag(m)):.2f} % (mean diagonal)" if m else ""
        auc = "" if r["auc"] is None else f"{r['auc']:.2f}"
        if r["accuracy"] is None:
            numbers = f"{'not fitted: ' + r.get('error', '')[:60]}"
        else:
            numbers = f"{r['accuracy']:6.2f}{r['balanced_accuracy']:6.2f}{auc:>6}"
        lines.append(f"{r.get('participant', ''):<14}{r['detector']:<9}{r['feature'][:33]:<34}"
                     f"{r['classifier'][:21]:<22}{r['cv'][:10]:<11}{numbers}  {seed}")
    if "data" not in result["config"]:
        lines.append("Simulated accuracies say nothing about real data until real data is "
                     "run (--data DIR).")
    return lines
