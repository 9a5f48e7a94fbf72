"""Draw the docs' accuracy-against-SNR figure from ``decode benchmark`` runs.

``python docs/make_snr_figure.py --work DIR [--snr 1 4 8]`` simulates, for each SNR, one
seed-000 subject (2 sessions of 100 throws) and one seed-001 observer (1 session of 2
runs), as EDF files, runs ``decode benchmark`` on them (``--paradigm seed000``, ``seed001``
and ``errp``; about 3 minutes per SNR on 2 cores), keeps everything under ``DIR`` (a run
already there is reused), and writes ``docs/images/accuracy_vs_snr.png`` and the numbers
it drew as ``DIR/accuracy_vs_snr.json``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

IMAGES = Path(__file__).with_name("images")
BIN = Path(sys.executable).parent / "neurocoach"

#: (paradigm, detector, feature, classifier) -> the label drawn; balanced accuracy.
CURVES = {
    "seed000": [
        ("erd", "wc", "svm_rbf (seed's)", "seed 000's ERD/ERS pair (db4 % + RBF SVM)"),
        ("errp", "aar", "svm_poly (seed's)", "seed 000's ErrP pair (AAR(7) + poly SVM)"),
        ("erd", "db4 log energy D3-D4", "svm_rbf", "our ERD/ERS (db4 log energy + RBF SVM)"),
        ("errp", "1-10 Hz waveform bins", "lda_shrinkage", "our ErrP (waveform + LDA)"),
    ],
    "seed001": [
        ("errp5", "bipolar 0.15-0.7 s @64 Hz", "adaboost_ft",
         "seed 001's AdaBoost-FT, 5 classes (chance 0.2)"),
        ("errp", "bipolar xDAWN covariances + tangent space", "xdawn_ts_lr",
         "seed 001 data, error vs correct: xDAWN + TS + LR"),
    ],
    "errp": [
        ("errp", "EEG 0.15-0.7 s @64 Hz", "lda_shrinkage", "errp path: window + LDA"),
        ("errp", "EEG xDAWN covariances + tangent space", "xdawn_ts_lr",
         "errp path: xDAWN + TS + LR"),
        ("errp", "ocular ICA in folds (Fp1/Fp2/F7/F8) + 0.15-0.7 s @64 Hz", "lda_shrinkage",
         "errp path: ocular ICA in folds + LDA"),
    ],
}


def _run(args: list[str]) -> None:
    subprocess.run([str(BIN), *args], check=True, stdout=subprocess.DEVNULL)


def _benchmarks(work: Path, snr: str) -> dict[str, dict]:
    """The three benchmarks at one SNR, run where missing."""
    data0, data1 = work / f"data-seed000-snr{snr}", work / f"data-seed001-snr{snr}"
    if not data0.exists():
        _run(["data", "simulate", "--paradigm", "seed000", "--subjects", "1", "--sessions",
              "2", "--trials", "100", "--snr", snr, "--format", "edf", "--out", str(data0)])
    if not data1.exists():
        _run(["data", "simulate", "--paradigm", "seed001", "--subjects", "1", "--sessions",
              "1", "--runs", "2", "--snr", snr, "--format", "edf", "--out", str(data1)])
    out = {}
    for paradigm, data in (("seed000", data0), ("seed001", data1), ("errp", data1)):
        bench = work / f"bench-{paradigm}-snr{snr}"
        if not (bench / "benchmark.json").exists():
            _run(["decode", "benchmark", "--paradigm", paradigm, "--data", str(data),
                  "--out", str(bench)])
        out[paradigm] = json.loads((bench / "benchmark.json").read_text())
    return out


def _value(result: dict, detector: str, feature: str, classifier: str) -> float | None:
    for row in result["tables"]["classifiers"]:
        if (row["detector"], row["feature"], row["classifier"], row["cv"]) == (
                detector, feature, classifier, "stratified"):
            return row["balanced_accuracy"]
    return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--work", type=Path, required=True)
    parser.add_argument("--snr", nargs="+", default=["1", "4", "8"])
    args = parser.parse_args(argv)
    args.work.mkdir(parents=True, exist_ok=True)
    runs = {snr: _benchmarks(args.work, snr) for snr in args.snr}
    snrs = [float(s) for s in args.snr]
    drawn: dict[str, dict[str, list]] = {}
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    titles = {"seed000": "seed 000 data (7 ch): ERD/ERS and ErrP",
              "seed001": "seed 001 data (32 ch)", "errp": "seed 001 data, errp path"}
    for ax, (paradigm, curves) in zip(axes, CURVES.items(), strict=True):
        for detector, feature, classifier, label in curves:
            values = [_value(runs[s][paradigm], detector, feature, classifier)
                      for s in args.snr]
            drawn.setdefault(paradigm, {})[label] = values
            ax.plot(snrs, [float("nan") if v is None else v for v in values], "o-",
                    label=label)
        ax.axhline(0.5, color="k", linewidth=0.8, linestyle=":")
        ax.set_title(titles[paradigm], fontsize=9)
        ax.set_xlabel("data simulate --snr")
        ax.set_xticks(snrs)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("balanced accuracy, stratified CV (chance: dotted)")
    axes[0].set_ylim(0.0, 1.0)
    fig.suptitle("Decoding accuracy against the simulator's SNR (one simulated subject each)",
                 fontsize=10)
    fig.tight_layout()
    IMAGES.mkdir(exist_ok=True)
    fig.savefig(IMAGES / "accuracy_vs_snr.png", dpi=100)
    plt.close(fig)
    (args.work / "accuracy_vs_snr.json").write_text(json.dumps(
        {"snr": snrs, "balanced_accuracy": drawn}, indent=1))
    print(json.dumps({"snr": snrs, "balanced_accuracy": drawn}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
