"""What seed 000's eye-blink ICA removes on seven electrodes (issue 24 item 2).

    .venv/bin/python benchmarks/bench_blink_ica.py [--trials 400] [--seed 5]

The simulator draws blinks after every other part of a trial, so the same seed gives the
same brain signals with and without them (``EEGSimulatorParams.blink_uv``). This script
simulates ``--trials`` throws of a blinking person (200 uV at the frontal pole), applies
the common average, fits :func:`neurocoach.eeg.detectors.blink_ica` (FastICA, Fz as the
EOG proxy) and prints, per channel, the RMS distance (uV) to the blink-free common-average
data of the raw data and of the ICA-cleaned data, and their ratio: below 1 the ICA
brought the data closer to the brain signals, above 1 it removed more than blinks.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from neurocoach.eeg.detectors import blink_ica
from neurocoach.eeg.preprocess import common_average_reference
from neurocoach.eeg.simulate import (
    DEFAULT_PARAMS,
    SEED000_CHANNELS,
    TYPICAL_BLINK_UV,
    simulate_trials,
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=400)
    parser.add_argument("--seed", type=int, default=5)
    args = parser.parse_args(argv)
    erd = np.ones(args.trials, bool)
    errp = np.random.default_rng(args.seed + 1).random(args.trials) < 0.5
    blinking = dataclasses.replace(DEFAULT_PARAMS, blink_uv=TYPICAL_BLINK_UV)
    raw = common_average_reference(
        simulate_trials(erd, errp, np.random.default_rng(args.seed), blinking))
    brain = common_average_reference(
        simulate_trials(erd, errp, np.random.default_rng(args.seed), DEFAULT_PARAMS))
    ica = blink_ica(SEED000_CHANNELS, DEFAULT_PARAMS.sfreq_hz).fit(raw)
    cleaned = ica.transform(raw)
    before = np.sqrt(((raw - brain) ** 2).mean(axis=(0, 2))) * 1e6
    after = np.sqrt(((cleaned - brain) ** 2).mean(axis=(0, 2))) * 1e6
    print(f"blink ICA, {args.trials} trials, seed {args.seed}: components removed "
          f"{ica.ica_.exclude} of {ica.ica_.n_components_}")
    print("channel  raw-brain uV  cleaned-brain uV  ratio")
    for name, b, a in zip(SEED000_CHANNELS, before, after, strict=True):
        print(f"{name:>7}  {b:12.2f}  {a:16.2f}  {a / b:5.2f}")
    print(f"all      {np.sqrt((before ** 2).mean()):12.2f}  {np.sqrt((after ** 2).mean()):16.2f}"
          f"  {np.sqrt((after ** 2).mean() / (before ** 2).mean()):5.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
