"""The learner comparison's figures (``neurocoach learn compare``), matplotlib Agg."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["save_fig6"]


def save_fig6(fig6: dict, path: Path, accuracy: float = 0.9) -> Path | None:
    """Plot the Fig. 6 curves at one decoder accuracy; return the path (None if absent)."""
    key = str(accuracy)
    curves = {name: c[key] for name, c in fig6.items() if key in c}
    if not curves:
        return None
    fig, ax = plt.subplots(figsize=(11, 6))
    colours = plt.get_cmap("tab20").colors
    styles = {"raw": "-", "surrogate": "--", "posterior": ":"}
    seed_styles = {"seed-paper": "-", "seed-paper-mended": "--", "seed-normalised": ":"}
    for i, (name, curve) in enumerate(sorted(curves.items())):
        reward = name.split("+")[1] if "+" in name else "raw"
        seed = name in seed_styles
        ax.plot(np.arange(1, len(curve) + 1), curve,
                seed_styles[name] if seed else styles.get(reward, "-"),
                color="black" if seed else colours[i % len(colours)], label=name,
                lw=1.6 if seed else 1.1)
    ax.set_xlabel("trial per state")
    ax.set_ylabel("P(chosen action is a winning action)")
    ax.set_title(f"Winning-action selection, decoder balanced accuracy {accuracy}\n"
                 "solid: decoded bit, dashed: surrogate, dotted: posterior; "
                 "black: seed 000's rules", fontsize=10)
    ax.set_ylim(0, 1)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
