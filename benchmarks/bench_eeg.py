"""Speed of the EEG layer (issue 3), printed as ratios to their budgets.

    .venv/bin/python benchmarks/bench_eeg.py [--quick]

1. Online: one ErrP epoch, from raw samples (7 channels, trial start to the end of the
   flight window) to a decision, with our fitted detector (causal filter, window, bin
   means, shrinkage LDA) and with seed 000's (CAR, Chebyshev, AAR(7), polynomial SVM);
   p99 over repeated single-epoch calls on one core, against the issue's 5 ms target
   and the seed's 650 ms budget.
2. Offline: features of seed 000's protocol at paper size (18,000 throws: 36,000
   ERD/ERS windows with db4 energies and AAR, 18,000 ErrP windows), against 60 s.
3. Simulator: seed 001's 32 channels at 256 Hz, simulated seconds per wall second,
   against the 100x target.
"""

from __future__ import annotations

import argparse
import logging
import time

import numpy as np
from sklearn.pipeline import Pipeline
from threadpoolctl import threadpool_limits

from neurocoach.eeg import detectors as det
from neurocoach.eeg.features import AARFeatures, WaveletEnergy
from neurocoach.eeg.simulate import simulate_trials
from neurocoach.eeg.simulate_seed001 import SEED001_DEFAULT, simulate_seed001

logger = logging.getLogger("bench_eeg")


def online_latency(n_calls: int) -> None:
    rng = np.random.default_rng(0)
    errp = rng.random(300) < 0.58
    trials = simulate_trials(np.ones(300, bool), errp, rng)
    X, y = det.errp_epochs(trials, errp)
    for name, pipe in (("ours", det.make_errp_detector_ours()),
                       ("seed 000", det.make_errp_detector())):
        pipe.fit(X, y)
        one = X[:1]
        pipe.predict(one)
        times = []
        for k in range(n_calls):
            t = time.perf_counter()
            pipe.predict(X[k % X.shape[0]][None])
            times.append(time.perf_counter() - t)
        p99 = float(np.percentile(times, 99)) * 1e3
        p50 = float(np.percentile(times, 50)) * 1e3
        print(f"online ErrP epoch, {name:8s}: p99 {p99:7.2f} ms (median {p50:.2f}) = "
              f"{p99 / 5.0:6.3f} x the 5 ms target = {p99 / 650.0:.4f} x the seed's 650 ms "
              f"budget ({n_calls} calls)")


def offline_features(n_trials: int) -> None:
    rng = np.random.default_rng(1)
    errp = rng.random(n_trials) < 0.58
    t = time.perf_counter()
    trials = np.concatenate([simulate_trials(np.ones(m, bool), errp[i:i + m], rng)
                             for i, m in ((i, min(2000, n_trials - i))
                                          for i in range(0, n_trials, 2000))])
    sim_s = time.perf_counter() - t
    t = time.perf_counter()
    X_erd, _ = det.erd_epochs(trials)
    X_errp, _ = det.errp_epochs(trials, errp)
    for X, front in ((X_erd, det.make_erd_detector()), (X_errp, det.make_errp_detector())):
        Z = Pipeline(front.steps[:-3]).fit(X).transform(X)
        WaveletEnergy().fit_transform(Z)
        AARFeatures().fit_transform(Z)
    feat_s = time.perf_counter() - t
    ratio = feat_s / 60.0 * 18000 / n_trials
    print(f"offline features, {n_trials} throws: {feat_s:6.1f} s = {ratio:.3f} x the 60 s "
          f"budget (scaled to 18,000), {1e3 * feat_s / n_trials:.2f} ms per throw "
          f"(simulating them took {sim_s:.1f} s)")


def simulator_speed() -> None:
    simulate_seed001(np.random.default_rng(0), SEED001_DEFAULT, 1)
    t = time.perf_counter()
    raw = simulate_seed001(np.random.default_rng(1), SEED001_DEFAULT, 4)
    wall = time.perf_counter() - t
    rate = raw.times[-1] / wall
    print(f"seed-001 simulator (32 ch, 256 Hz): {rate:7.1f} x real time = {rate / 100:.2f} x "
          f"the 100x target ({raw.times[-1]:.0f} s simulated in {wall:.2f} s)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2,000 throws, 300 calls")
    args = parser.parse_args()
    with threadpool_limits(limits=1):
        online_latency(300 if args.quick else 2000)
        simulator_speed()
        offline_features(2000 if args.quick else 18000)


if __name__ == "__main__":
    main()
