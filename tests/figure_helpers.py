"""The figures a call saves, as matplotlib drew them: for tests that read their artists.

``saved_figures(monkeypatch)`` wraps :meth:`matplotlib.figure.Figure.savefig` (the
library's own method, whatever module calls it), so a test can ask what a figure holds
-- its lines, their labels and values -- instead of only that a PNG exists.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure


def saved_figures(monkeypatch) -> dict[str, Figure]:
    """File name -> the Figure saved under it, filled as the code under test saves."""
    saved: dict[str, Figure] = {}
    real = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        saved[Path(fname).name] = self
        return real(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved


def lines(fig: Figure) -> list[tuple[int, str, np.ndarray]]:
    """(axes index, label, y values) of every line drawn on the figure's axes."""
    return [(i, line.get_label(), np.asarray(line.get_ydata(), dtype=float))
            for i, ax in enumerate(fig.axes) for line in ax.get_lines()]


def horizontal_lines(fig: Figure) -> list[tuple[int, str, float]]:
    """(axes index, label, y) of every horizontal reference line (``axhline``)."""
    return [(i, label, float(y[0])) for i, label, y in lines(fig)
            if y.size == 2 and y[0] == y[1]]


def vertical_lines(fig: Figure) -> list[tuple[int, str, float]]:
    """(axes index, label, x) of every vertical reference line (``axvline``)."""
    return [(i, line.get_label(), float(line.get_xdata()[0]))
            for i, ax in enumerate(fig.axes) for line in ax.get_lines()
            if len(line.get_xdata()) == 2 and line.get_xdata()[0] == line.get_xdata()[1]]
