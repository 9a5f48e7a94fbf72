"""ERP figures: two conditions' averages with the per-sample ANOVA shaded."""

from __future__ import annotations

import numpy as np
import scipy.stats

__all__ = ["erp_contrast"]


def erp_contrast(ax, t_s: np.ndarray, a_uv: np.ndarray, b_uv: np.ndarray,
                 labels: tuple[str, str], title: str, xlabel: str) -> None:
    """Plot the mean of two sets of epochs at one site, shading p < 0.05.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    t_s : ndarray, shape (n_times,)
        Time of each sample from the event, s.
    a_uv, b_uv : ndarray, shapes (n_a, n_times) and (n_b, n_times)
        The two conditions' epochs at the site, µV.
    labels : (str, str)
        Legend entries.
    title, xlabel : str
    """
    _, p = scipy.stats.f_oneway(a_uv, b_uv, axis=0)
    ax.plot(t_s, a_uv.mean(0), label=labels[0])
    ax.plot(t_s, b_uv.mean(0), label=labels[1])
    ax.fill_between(t_s, 0, 1, where=p < 0.05, transform=ax.get_xaxis_transform(),
                    color="0.85", step="mid")
    ax.axvline(0, color="k", lw=0.6)
    ax.set_title(f"{title} (ANOVA p<0.05 shaded)", fontsize=8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("µV")
    ax.legend(fontsize=6)
