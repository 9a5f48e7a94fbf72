"""Seed 002's figures: the spread drawn on the EEG-accuracy figure."""

import numpy as np
import pytest
from scipy import stats

from neurocoach.report.seed002_figures import eeg_fig, spread_caption, success_spread


def _row(model, accuracy, seeds, episodes=100):
    return {"eeg_model": model, "eeg_accuracy": accuracy,
            "test_success_mean": float(np.mean(seeds)),
            "final_test_episodes": episodes * len(seeds),
            "per_seed": [{"final_test_success": s} for s in seeds]}


def test_spread_is_the_standard_error_over_seeds():
    seeds = [0.81, 1.0, 0.96]
    assert success_spread(_row("raw", 0.8, seeds)) == pytest.approx(stats.sem(seeds))


def test_one_seed_falls_back_to_the_binomial_error_of_its_episodes():
    row = _row(None, None, [0.9], episodes=100)
    assert success_spread(row) == pytest.approx(np.sqrt(0.9 * 0.1 / 100))


def test_the_caption_says_s_e_over_seeds_only_where_there_are_seeds():
    """Issue 25 item 6: one seed was captioned "s.e. over seeds"."""
    three, one = _row("raw", 0.8, [0.8, 0.9, 1.0]), _row("raw", 0.6, [0.9])
    assert spread_caption([three, three]).startswith("mean, s.e. over seeds")
    assert "over seeds" not in spread_caption([one, one])
    assert "binomial" in spread_caption([one, one])
    assert "over seeds" in spread_caption([three, one]) and "binomial" in spread_caption(
        [three, one])


def test_eeg_figure_is_written_with_every_series(tmp_path):
    rows = [_row(None, None, [0.81, 1.0, 0.96]),
            _row("raw", 0.8, [0.85, 0.94, 1.0]), _row("raw", 0.6, [0.9, 1.0, 0.61]),
            _row("surrogate", 0.8, [1.0, 0.63, 0.99])]
    path = tmp_path / "eeg_accuracy.png"
    eeg_fig(path, rows)
    assert path.stat().st_size > 1000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_eeg_rows_writes_no_figure(tmp_path):
    eeg_fig(tmp_path / "eeg_accuracy.png", [])
    assert not (tmp_path / "eeg_accuracy.png").exists()


def _run(algo, stage, seed_index=0):
    episodes = np.arange(1, 201)
    return {"spec": {"algo": algo, "stage": stage, "condition": "default:0.1",
                     "eeg_model": None, "seed_index": seed_index},
            "train_episodes": [[50 * e, -50.0 + 0.1 * e, 0.0] for e in episodes],
            "evals": [{"episodes": 10 * k, "train_success": 0.1 * k, "test_success": 0.1 * k}
                      for k in range(1, 6)]}


def test_figs_3_to_5_draw_the_seed_s_reported_levels_beside_ours(tmp_path, monkeypatch):
    """Issue 25 item 5: each panel carries the plateau or success level the seed's text
    gives for it (Fig. 3: PPO -50/-30/-50, DDPG+HER -10/-14/-44; Figs. 4-5: DDPG+HER's)."""
    from figure_helpers import horizontal_lines, saved_figures
    from neurocoach.experiments.seed002.reported import SEED002_REPORTED
    from neurocoach.report.seed002_figures import write_all

    figures = saved_figures(monkeypatch)
    results = [_run(a, st) for a in ("ppo", "ddpg_her", "tqc_her") for st in (1, 2, 3)]
    write_all(tmp_path, results, [], [], SEED002_REPORTED)
    fig3 = horizontal_lines(figures["fig3_rewards.png"])
    # panels row by stage, column by algorithm (ppo, ddpg_her, tqc_her)
    assert {(i, y) for i, _, y in fig3} == {(0, -50), (1, -10), (3, -30), (4, -14), (6, -50),
                                            (7, -44)}  # tqc_her is not the seed's: no line
    assert all(label.startswith("seed 002") for _, label, _ in fig3)
    train = horizontal_lines(figures["fig4_train_success.png"])
    test = horizontal_lines(figures["fig5_test_success.png"])
    assert [(i, y) for i, _, y in train] == [(0, 0.7), (1, 0.8), (2, 0.2)]
    assert [(i, y) for i, _, y in test] == [(0, 1.0), (1, 1.0), (2, 0.84)]
    assert "max" in test[2][1] and "max" not in test[0][1]
