"""Printed tables fit 80 columns with their widest values (issue 25 item 4).

The tables are rendered from results of the shape the commands write, with the longest
names and numbers each command can print (seed 002's 12 seeds of 7,680,000 steps, the
longest learner name of ``learn compare``), on an 80-column console: nothing may be cut
(rich marks a cut cell with an ellipsis) and no line may pass 80 characters.
"""

import os

from rich.console import Console

from neurocoach.experiments.seed000 import learn_compare as lc
from neurocoach.experiments.seed002 import config as seed002_config
from neurocoach.report import learn_tables, seed002_tables


def rendered(*tables) -> str:
    console = Console(width=80, record=True, file=open(os.devnull, "w"))
    for table in tables:
        console.print(table)
    return console.export_text()


def fits_80(text: str) -> None:
    assert "…" not in text
    assert max(len(line) for line in text.splitlines()) <= 80, text


LONGEST_ALGORITHM = max(seed002_config.ALGORITHM_NAMES, key=len)


def seed002_results() -> dict:
    row = {"algorithm": "ddpg_her", "stage": 3, "condition": "default:0.1", "seeds": 12,
           "timesteps": 7_680_000, "test_success_mean": 0.4012, "test_success_max": 0.7,
           "episodes_to_converge": 123456.0, "fraction_of_oracle": 0.4321,
           "oracle_success_same_episodes": 0.9275}
    eeg = {**row, "algorithm": "tqc_her", "eeg_model": "surrogate", "eeg_accuracy": 0.85}
    return {
        "size": "paper",
        "results": [row, {**row, "algorithm": "tqc_her", "stage": 2, "fraction_of_oracle": None},
                    {**row, "algorithm": LONGEST_ALGORITHM}],
        "anchors": [{"stage": 3, "condition": "default:0.1", "random_success": 0.01,
                     "textbook_success": 0.8025, "oracle_success": 0.9275}],
        "eeg": {"rows": [eeg, {**eeg, "eeg_model": None}]},
        "seed_reported": {"table_i": [{"condition": "default:0.1", "test_success_max": 0.927,
                                       "test_success_mean": 0.757}]},
    }


def test_seed002_tables_fit_80_columns_and_keep_the_seed_beside_ours():
    results = seed002_results()
    text = rendered(seed002_tables.results_table(results), seed002_tables.anchors_table(results),
                    seed002_tables.eeg_table(results))
    fits_80(text)
    assert "seed 002's Table I max/mean" in " ".join(text.split())  # the legend
    assert "12x7680k" in text and "0.927/0.757" in text  # the seed's cell beside ours
    eeg_lines = text.split("Learnt from a decoded EEG reward")[1].splitlines()
    surrogate = next(i for i, line in enumerate(eeg_lines) if "surrogate" in line)
    assert eeg_lines[surrogate + 1].split() == ["0.85"] and "env" in text  # model / accuracy
    assert "0.432" in text and "0.80" in text  # of oracle, textbook
    # the longest --algos name, whole, on lines broken after its underscores
    assert [line.split()[0] for line in text.splitlines() if line.startswith(
        ("ddpg_her_ ", "seed_ ", "reward_ ", "ball_moved "))] == [
            "ddpg_her_", "seed_", "reward_", "ball_moved"], text


def test_learn_compare_tables_fit_80_columns_with_the_longest_learner_name():
    names = lc.learner_groups()["all"]
    longest = max(names, key=len)
    row = {"decoder_accuracy": 0.9, "budget": 50, "oracle_ratio": 0.98765,
           "ci95": [0.95432, 1.0], "runs": 100, "channel": "binary"}
    results = {
        "results": [{**row, "learner": longest}, {**row, "learner": "ucb1", "channel": "eeg"}],
        "channels": {"eeg": {"measured": {"balanced_accuracy": 0.8765, "errp_sensitivity": 0.9,
                                          "errp_specificity": 0.95, "used_share_success": 0.9,
                                          "used_share_failure": 0.85}}},
    }
    text = rendered(learn_tables.summary_table(results), learn_tables.eeg_table(results))
    fits_80(text)
    assert longest in text


def test_a_replay_s_summary_says_its_latency_is_its_own():
    from neurocoach.report.live_tables import summary_lines

    result = {"paradigm": "seed001", "trials": [], "config": {"protocol": {"deadline_s": 0.5}},
              "latency_ms": {"p50": 2.0, "p99": 4000.0, "max": 4000.0, "n": 3}}
    session, replay = summary_lines(result)[1], summary_lines(result, replay=True)[1]
    assert session.startswith("latency (window's last sample to the decision): p50 2.0 ms")
    assert replay.startswith("the replay's own latency (its playback waits for its loop")
    assert session.endswith(replay.split("): ", 1)[1]) and "deadline 500 ms" in replay
