"""Speed of the learners at seed 000's size (36 states x 2**18 actions), as ratios.

Run: ``.venv/bin/python benchmarks/bench_learners.py``. Every figure is measured in
this run; ratios are to the dense L_R-I automaton's update plus selection on one state
of a 36 x 2**18 SAPM (the reference), so they compare across machines. The issue's
targets: a seed-sized SAPM under 100 MB, one update plus one selection under 5 ms, the
factored automaton under 50 microseconds.

``--before PATH`` also times another version of ``neurocoach/learn/factored.py`` (for
example ``git show REV:src/neurocoach/learn/factored.py > /tmp/factored_before.py``) in
the same run, on the same draws, checks that both end with identical probabilities and
plans, and prints the ratio of the two.
"""

from __future__ import annotations

import argparse
import importlib.util
import time

import numpy as np

from neurocoach.learn.automaton import LearningAutomaton
from neurocoach.learn.factored import FactoredAutomaton
from neurocoach.learn.linear_automata import LinearAutomaton
from neurocoach.learn.seed_rules import DenseSeedAutomaton

N_STATES, N_ACTIONS = 36, 2**18


def per_call(step, n: int) -> float:
    """Median seconds of one call of ``step(i)`` over ``n`` calls (after a warm-up)."""
    for i in range(3):
        step(i)
    times = []
    for i in range(n):
        t0 = time.perf_counter()
        step(i)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def load_factored(path: str):
    """The ``FactoredAutomaton`` class of another version of ``factored.py``."""
    spec = importlib.util.spec_from_file_location("factored_before", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.FactoredAutomaton


def compare_factored(before_cls, n: int = 5000) -> None:
    """Time this version against ``before_cls`` on the same draws; print the ratio."""
    one = np.array([7])
    every = np.arange(N_STATES)
    for label, states in (("one state", one), ("all 36 states", every)):
        timings = {}
        ends = {}
        for name, cls in (("before", before_cls), ("now", FactoredAutomaton)):
            learner = cls(N_STATES, (2,) * 18, scheme="lri", rate=0.1)
            rng = np.random.default_rng(1)
            outcomes = np.random.default_rng(2).random((n + 3, len(states))) < 0.3

            def step(i, learner=learner, rng=rng, outcomes=outcomes):
                a = learner.select(states, rng)
                learner.update(states, a, outcomes[i], rng)

            timings[name] = per_call(step, n)
            ends[name] = (learner.probabilities_.copy(), learner.plan(None))
        same = (np.array_equal(ends["before"][0], ends["now"][0])
                and np.array_equal(ends["before"][1], ends["now"][1]))
        print(f"factored automaton, {label}: before {timings['before'] * 1e6:.1f} us, now "
              f"{timings['now'] * 1e6:.1f} us, "
              f"now / before {timings['now'] / timings['before']:.3f}; "
              f"identical probabilities and plans: {same}")


def main(before: str | None = None) -> None:
    rng = np.random.default_rng(0)
    one = np.array([7])

    dense = LinearAutomaton(N_STATES, N_ACTIONS, scheme="lri", a=0.1)

    def dense_step(i):
        a = dense.select(one, rng)
        dense.update(one, a, np.array([i % 3 == 0]), rng)

    sparse = LearningAutomaton(N_STATES, N_ACTIONS)

    def sparse_step(i):
        a = sparse.select(7, rng)
        sparse.update(7, a, i % 3 == 0)

    seed_dense = DenseSeedAutomaton(N_STATES, N_ACTIONS)

    def seed_dense_step(i):
        a = seed_dense.select(one, rng)
        seed_dense.update(one, a, np.array([i % 3 == 0]))

    factored = FactoredAutomaton(N_STATES, (2,) * 18, scheme="lri", rate=0.1)

    def factored_step(i):
        a = factored.select(one, rng)
        factored.update(one, a, np.array([i % 3 == 0]), rng)

    every = np.arange(N_STATES)
    factored_all = FactoredAutomaton(N_STATES, (2,) * 18, scheme="lri", rate=0.1)

    def factored_all_step(i):
        a = factored_all.select(every, rng)
        factored_all.update(every, a, rng.random(N_STATES) < 0.3, rng)

    reference = per_call(dense_step, 200)
    rows = [
        ("dense L_R-I, 36 x 2**18, update + select, one state (reference)", reference),
        ("seed 000's rule, sparse rows (LearningAutomaton), one state", per_call(sparse_step, 200)),
        ("seed 000's rule, dense transcription, one state", per_call(seed_dense_step, 100)),
        ("factored automaton, 18 binary members, one state", per_call(factored_step, 2000)),
        ("factored automaton, all 36 states at once", per_call(factored_all_step, 2000)),
    ]
    memory_mb = dense.probabilities_.nbytes / 2**20
    print(f"dense SAPM 36 x 2**18 float64: {memory_mb:.1f} MB (target < 100 MB)")
    print(f"{'what':68s} {'per call':>12s} {'/ reference':>12s}")
    for name, seconds in rows:
        print(f"{name:68s} {seconds * 1e6:9.1f} us {seconds / reference:12.4f}")
    print(f"targets: dense update + select < 5 ms: {'met' if reference < 5e-3 else 'NOT met'}; "
          f"factored < 50 us: {'met' if rows[3][1] < 50e-6 else 'NOT met'}")
    if before is not None:
        compare_factored(load_factored(before))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", help="another version of factored.py to time against")
    main(parser.parse_args().before)
