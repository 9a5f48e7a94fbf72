"""The decoding benchmarks' figures (``neurocoach decode benchmark``), matplotlib Agg."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mne  # noqa: E402
import numpy as np  # noqa: E402

from neurocoach.eeg.montages import with_template_positions  # noqa: E402
from neurocoach.report.decode_tables import seed_accuracy  # noqa: E402
from neurocoach.report.erp_figures import erp_contrast  # noqa: E402

logger = logging.getLogger(__name__)

__all__ = ["accuracy_vs_snr", "errp_grand_average", "seed000_classifiers", "seed001_erps"]


def seed000_classifiers(out: Path, rows: list[dict], reported: dict | None = None) -> None:
    """``seed000_classifiers.png``: every 5-fold accuracy with its 95 % interval.

    ``reported`` (seed 000's Table II, as ``benchmark.json``'s ``seed_reported``) adds the
    seed's accuracy for each of its pairs as a black mark on the same row.
    """
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    for ax, detector in zip(axes, ("erd", "errp"), strict=True):
        sel = [r for r in rows if r["detector"] == detector and r["cv"] == "stratified"
               and r["accuracy"] is not None]
        names = [f"{r['classifier']}\n{r['feature']}" for r in sel]
        acc = [r["accuracy"] for r in sel]
        err = np.array([[a - r["ci95"][0], r["ci95"][1] - a] for a, r in zip(acc, sel,
                                                                              strict=True)]).T
        ax.barh(range(len(sel)), acc, xerr=err, color="tab:blue", label="ours (95 % CI)")
        if reported is not None:
            seed = [seed_accuracy("seed000", reported, r) for r in sel]
            shown = [(i, v) for i, v in enumerate(seed) if v is not None]
            if shown:
                ax.plot([v for _, v in shown], [i for i, _ in shown], "k|", ms=12, mew=2,
                        label="seed 000 Table II")
        ax.set_yticks(range(len(sel)), names, fontsize=7)
        ax.invert_yaxis()
        ax.axvline(0.5, color="k", lw=0.8, ls="--")
        ax.set_title(f"{detector}: 5-fold accuracy", fontsize=10)
        ax.set_xlabel("accuracy (chance 0.5: dashed)")
        ax.set_xlim(0, 1)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2)
    fig.tight_layout()
    fig.savefig(out / "seed000_classifiers.png", dpi=120)
    plt.close(fig)


def accuracy_vs_snr(out: Path, snr: list[dict]) -> None:
    """``seed001_accuracy_vs_snr.png``: error vs correct against the simulator's SNR."""
    fig, ax = plt.subplots(figsize=(5, 3.5))
    x = [r["snr"] for r in snr]
    ax.plot(x, [r["balanced_accuracy"] for r in snr], "o-", label="balanced accuracy")
    ax.plot(x, [r["auc"] for r in snr], "s--", label="AUC")
    ax.set_xscale("log", base=2)
    ax.axhline(0.5, color="k", lw=0.8, ls=":")
    ax.set_xlabel("simulator SNR (x task-signal amplitude)")
    ax.set_ylabel("error vs correct, 10-fold")
    ax.legend()
    fig.tight_layout()
    fig.savefig(out / "seed001_accuracy_vs_snr.png", dpi=120)
    plt.close(fig)


def seed001_erps(out: Path, per_subject: list[dict], confusion: dict,
                 class_names: tuple[str, ...]) -> list[str]:
    """Seed 001's grand averages at Cz with per-time-point ANOVA, topographies, confusion.

    Parameters
    ----------
    per_subject : list of dict
        Per subject: ``cz_uv`` (n_epochs, n_times) at Cz in µV, ``y`` (n_epochs,) the
        five classes (2 = correct), ``t_s`` (n_times,), and for the first subject
        ``info`` (mne.Info) and ``epochs_v`` (n_epochs, n_channels, n_times), volts.
    confusion : dict
        Participant label -> 5x5 fractions (rows: true class).

    Returns
    -------
    list of str
        The file names written into ``out``.
    """
    names = []
    contrasts = (("error vs correct", lambda y: y != 2, lambda y: y == 2),
                 ("left vs right", lambda y: y < 2, lambda y: y > 2),
                 ("large vs small", lambda y: (y == 0) | (y == 4), lambda y: (y == 1) | (y == 3)))
    fig, axes = plt.subplots(len(per_subject), 3, figsize=(13, 3.2 * len(per_subject)),
                             squeeze=False)
    for row, subject in enumerate(per_subject):
        X, y, t = subject["cz_uv"], subject["y"], subject["t_s"]
        for col, (title, a, b) in enumerate(contrasts):
            erp_contrast(axes[row, col], t, X[a(y)], X[b(y)], tuple(title.split(" vs ")),
                         f"P{row + 1} Cz: {title}", "time after stimulus (s)")
    fig.tight_layout()
    fig.savefig(out / "seed001_erp_cz_anova.png", dpi=110)
    plt.close(fig)
    names.append("seed001_erp_cz_anova.png")
    # topographies of error minus correct at the artifact peak and at N3
    first = per_subject[0]
    info = with_template_positions(first["info"])
    if info is None:
        logger.warning("seed001_topographies.png not drawn: no channel of the recording has "
                       "a position, and none is named as on the 10-20 template")
    else:
        names.append(_topographies(out, first, info))
    if confusion:
        fig, axes = plt.subplots(1, len(confusion), figsize=(4.5 * len(confusion), 4),
                                 squeeze=False)
        for ax, (label, mat) in zip(axes[0], confusion.items(), strict=True):
            ax.imshow(np.asarray(mat) * 100, vmin=0, vmax=100, cmap="Blues")
            for i in range(5):
                for j in range(5):
                    ax.text(j, i, f"{100 * mat[i][j]:.0f}", ha="center", va="center",
                            fontsize=7)
            ax.set_xticks(range(5), class_names, fontsize=6, rotation=30)
            ax.set_yticks(range(5), class_names, fontsize=6)
            ax.set_title(f"{label}: AdaBoost-FT, % of true class", fontsize=8)
        fig.tight_layout()
        fig.savefig(out / "seed001_confusion.png", dpi=110)
        plt.close(fig)
        names.append("seed001_confusion.png")
    return names


def _topographies(out: Path, first: dict, info: mne.Info) -> str:
    """``seed001_topographies.png``: error - correct and left - right at three latencies."""
    full, y, t = first["epochs_v"], first["y"], first["t_s"]
    diff = full[y != 2].mean(0) - full[y == 2].mean(0)
    lr = full[y < 2].mean(0) - full[y > 2].mean(0)
    fig, axes = plt.subplots(1, 3, figsize=(9, 3))
    for ax, (title, data, lat) in zip(axes, (("error - correct, 0.40 s (N3)", diff, 0.40),
                                             ("left - right errors, 0.26 s (saccade)", lr, 0.26),
                                             ("left - right errors, 0.45 s", lr, 0.45)),
                                      strict=True):
        k = int(np.argmin(np.abs(t - lat)))
        mne.viz.plot_topomap(data[:, k] * 1e6, info, axes=ax, show=False)
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "seed001_topographies.png", dpi=110)
    plt.close(fig)
    return "seed001_topographies.png"


def errp_grand_average(out: Path, X: np.ndarray, y: np.ndarray, subj: np.ndarray,
                       names: list[str], sfreq: float, tmin_s: float) -> str | None:
    """``errp_grand_average.png``: error and correct averages at FCz, Cz or Fz per subject.

    ``X`` is ``(n_epochs, n_channels, n_times)`` in volts from ``tmin_s``; returns the
    file name, or None when none of the three sites is recorded."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    site = next((c for c in ("FCz", "Cz", "Fz") if c in names), None)
    if site is None:
        return None
    k = names.index(site)
    t = tmin_s + np.arange(X.shape[2]) / sfreq
    subjects = np.unique(subj)
    fig, axes = plt.subplots(1, len(subjects), figsize=(4.2 * len(subjects), 3.2),
                             squeeze=False)
    for ax, s in zip(axes[0], subjects, strict=True):
        m = subj == s
        err, cor = X[m & (y == 1), k] * 1e6, X[m & (y == 0), k] * 1e6
        erp_contrast(ax, t, err, cor, (f"error (n={len(err)})", f"correct (n={len(cor)})"),
                     f"sub-{s} {site}", "time after feedback (s)")
    fig.tight_layout()
    name = "errp_grand_average.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name
