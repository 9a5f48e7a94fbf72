"""Seed 000's closed loop on a tiny config: results, determinism, resume after SIGKILL."""

import json
import os
import sqlite3
import subprocess
import sys

import pytest
from threadpoolctl import threadpool_info

from neurocoach._validate import InputError
from neurocoach.experiments.seed000 import study as seed000
from neurocoach.store.run_dir import RESULTS_FILENAME
from neurocoach.store.run_store import STORE_FILENAME
from store_helpers import count_trials, kill_after

TINY = dict(n_experts=2, throws_per_session=4, n_calibration_trials=120,
            robot_throws_per_state=5, n_trainees=1, coaching_throws_per_session=2)


def tiny_config():
    return seed000.Seed000Config.preset("small", **TINY)


def comparable(results):
    return {k: v for k, v in results.items() if k != "versions"}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("tiny")
    results = seed000.run(run_dir, tiny_config(), rng_seed=11)
    return run_dir, results


def test_results_file_has_the_contract_keys_and_ranges(tiny_run):
    run_dir, results = tiny_run
    on_disk = json.loads((run_dir / RESULTS_FILENAME).read_text())
    assert comparable(on_disk) == json.loads(json.dumps(comparable(results)))
    for name in ("erd", "errp"):
        for key in ("accuracy", "sensitivity", "specificity"):
            assert 0.0 <= on_disk["detectors"][name][key] <= 1.0
    assert 0.0 <= on_disk["teaching"]["expert_success_rate"] <= 1.0
    assert 0.0 <= on_disk["robot"]["success_rate"] <= 1.0
    rows = on_disk["robot"]["by_state"]
    assert len(rows) == 36
    for row in rows:
        assert row["distance_ft"] in (4, 5, 6, 7)
        for key in ("success_rate", "within_6in", "within_8in", "within_10in",
                    "expert_success_rate"):
            assert 0.0 <= row[key] <= 1.0
        assert row["within_6in"] <= row["within_8in"] <= row["within_10in"]
    coaching = on_disk["coaching"]
    for key in ("robot_coached_success", "human_coached_success"):
        assert 0.0 <= coaching[key] <= 1.0
    assert set(coaching["by_distance"]) == {"4", "5", "6", "7"}
    assert on_disk["rng_seed"] == 11
    assert on_disk["config"]["n_experts"] == 2
    assert "numpy" in on_disk["versions"]
    assert on_disk["seed_reported"]["robot"]["by_state"][0]["robot_success"] == 0.93
    assert on_disk["teaching"]["mode"] == "expert"
    assert "default" in on_disk["teaching"]["mode_note"]
    fig7 = on_disk["robot"]["fig7"]
    assert fig7["bin"] == {"tilt_deg": [0.0, 10.0], "pan_deg": [-15.0, 0.0]}
    for i, distance in enumerate(("4", "5", "6", "7")):
        bin_row = rows[9 * i]  # tilt [0, 10), pan [-15, 0) at that distance
        assert (bin_row["tilt_deg"], bin_row["pan_deg"]) == ([0.0, 10.0], [-15.0, 0.0])
        for key in ("within_6in", "within_8in", "within_10in"):
            assert fig7["by_distance"][distance][key] == bin_row[key]
            assert fig7["all_bins_by_distance"][distance][key] == pytest.approx(
                sum(r[key] for r in rows[9 * i:9 * i + 9]) / 9)
    assert on_disk["seed_reported"]["robot"]["fig7"]["values_printed"] is False
    assert "81.7 %" in on_disk["seed_reported"]["robot"]["table_v_reading"]
    for figure in on_disk["figures"]:
        assert (run_dir / figure).stat().st_size > 1000
    assert (run_dir / STORE_FILENAME).exists()


def test_store_holds_every_trial_once(tiny_run):
    run_dir, _ = tiny_run
    db = sqlite3.connect(run_dir / STORE_FILENAME)
    n = db.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    dupes = db.execute("SELECT COUNT(*) FROM (SELECT session_id, trial_index FROM trials "
                       "GROUP BY session_id, trial_index HAVING COUNT(*) > 1)").fetchone()[0]
    db.close()
    assert n == seed000.total_trials(tiny_config())
    assert dupes == 0


class _Enough(Exception):
    pass


def _first_trials(run_dir, n: int) -> list[tuple]:
    db = sqlite3.connect(run_dir / STORE_FILENAME)
    rows = db.execute("SELECT state, action, success, miss_radial_m, errp_probability "
                      "FROM trials ORDER BY trial_id LIMIT ?", (n,)).fetchall()
    db.close()
    return rows


def test_other_seed_throws_other_trials(tiny_run, tmp_path):
    """Seed 12's first 40 teaching throws are not seed 11's (the run is stopped there: the
    whole run is the other tests')."""
    run_dir, _ = tiny_run

    def stop_at_40(k):
        done.append(k)
        if sum(done) >= 40:
            raise _Enough

    done: list[int] = []
    with pytest.raises(_Enough):
        seed000.run(tmp_path / "other", tiny_config(), rng_seed=12, advance=stop_at_40)
    other, first = _first_trials(tmp_path / "other", 40), _first_trials(run_dir, 40)
    assert len(other) == len(first) == 40
    assert other != first


def test_a_complete_run_cannot_be_resumed_and_is_left_alone(tiny_run):
    run_dir, _ = tiny_run
    before = (run_dir / RESULTS_FILENAME).read_bytes()
    with pytest.raises(InputError, match="complete"):
        seed000.run(run_dir, resume=True)
    assert (run_dir / RESULTS_FILENAME).read_bytes() == before


CHILD = """
import sys
from neurocoach.experiments.seed000 import study as seed000
config = seed000.Seed000Config.preset("small", **{tiny})
if sys.argv[2:] == ["--resume"]:
    seed000.run(sys.argv[1], resume=True)
else:
    seed000.run(sys.argv[1], config, rng_seed=11)
"""


THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def test_resumed_after_sigkills_on_one_thread_ends_with_the_uninterrupted_results(
        tiny_run, tmp_path):
    """Killed in the teaching (100 trials), its resume killed late in the robot test (450),
    that resume killed in the coaching (560), the last resume run to its end: the results
    equal the uninterrupted run's, with every trial once.

    Every part runs in a child process with one BLAS/OpenMP thread, the uninterrupted run
    here with the default: on a machine whose default is more, the thread count is checked
    too (issue 24 item 6). One run killed three times costs about one run (a kill before the
    first trial, which leaves an empty store to resume, was dropped to keep the suite
    short)."""
    default_threads = max(pool["num_threads"] for pool in threadpool_info())
    _, uninterrupted = tiny_run
    run_dir = tmp_path / "killed"
    run_dir.mkdir()
    store = run_dir / STORE_FILENAME
    env = {**os.environ, **{name: "1" for name in THREAD_VARIABLES}}
    # the tiny run's phases: 36 states x 2 experts x 4 throws, 36 x 5 robot throws, coaching
    teaching, robot = 36 * 2 * 4, 36 * 5
    phases = [(0, teaching), (teaching, teaching + robot),
              (teaching + robot, seed000.total_trials(tiny_config()))]
    for k, kill_after_trials in enumerate((100, 450, 560, None)):
        command = [sys.executable, "-c", CHILD.format(tiny=TINY), str(run_dir),
                   *(["--resume"] if k else [])]
        if kill_after_trials is None:
            subprocess.run(command, env=env, check=True, timeout=300)
            break
        child = subprocess.Popen(command, env=env)
        kill_after(child, store, kill_after_trials, "run")
        assert not (run_dir / RESULTS_FILENAME).exists()
        low, high = phases[k]
        assert low <= count_trials(store) < high, (k, count_trials(store), phases[k])
    resumed = json.loads((run_dir / RESULTS_FILENAME).read_text())
    assert comparable(resumed) == json.loads(json.dumps(comparable(uninterrupted))), (
        f"resumed three times on one thread against uninterrupted on {default_threads}")
    assert count_trials(store) == seed000.total_trials(tiny_config())


def test_exploration_mode_lets_the_automaton_choose_and_is_reproducible(tmp_path):
    # two throws per session: each drawn cell is enacted by a search, the slow part
    config = seed000.Seed000Config.preset("small", **{**TINY, "n_experts": 1,
                                                     "throws_per_session": 2},
                                          teaching_mode="automaton")
    first = seed000.run(tmp_path / "a", config, rng_seed=3)
    again = seed000.run(tmp_path / "b", config, rng_seed=3)
    assert comparable(first) == comparable(again)
    assert first["teaching"]["mode"] == "automaton"
    assert "roulette wheel" in first["teaching"]["mode_note"]
    db = sqlite3.connect(tmp_path / "a" / STORE_FILENAME)
    actions = [a for (a,) in db.execute(
        "SELECT t.action FROM trials t JOIN sessions s ON s.session_id = t.session_id "
        "WHERE s.phase = 'teaching'")]
    db.close()
    # roulette draws over 2**18 actions: almost every throw is a new cell
    assert len(set(actions)) > 0.9 * len(actions)


def test_bad_config_values_are_refused_by_name():
    with pytest.raises(InputError, match="teaching_mode must be one of"):
        seed000.Seed000Config(teaching_mode="robot")
    with pytest.raises(InputError, match="detectors must be one of"):
        seed000.Seed000Config(detectors="magic")
    with pytest.raises(InputError, match="blink_uv"):
        seed000.Seed000Config(blink_uv=-5.0)
    with pytest.raises(InputError, match="ocular_ica"):
        seed000.Seed000Config(ocular_ica="yes")
    with pytest.raises(InputError, match="size must be one of"):
        seed000.Seed000Config.preset("huge")


def test_the_printed_tables_fit_80_columns(tiny_run):
    """Issue 25 item 4: nothing cut ("sensiti…", "[-15,…") or wrapped over lines."""
    from rich.console import Console

    from neurocoach.report.seed000_tables import all_tables

    _, results = tiny_run
    console = Console(width=80, record=True, file=open(os.devnull, "w"))
    for table in all_tables(results):
        console.print(table)
    text = console.export_text()
    assert "…" not in text
    assert max(len(line) for line in text.splitlines()) <= 80
    assert "paper ErrP: AAR(7) 8-30 Hz + poly SVM (g 1/n)" in " ".join(text.split())
