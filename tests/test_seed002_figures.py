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
