"""The adaptive target learner and the calibration-only worlds that choose its rule."""

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.experiments.decode.reported import SEED001_CONFUSION
from neurocoach.learn.basket_adaptive import (
    AdaptiveConfig,
    adaptive_hypotheses,
    run_target_adaptive,
)
from neurocoach.learn.basket_learners import QLearningConfig, run_q_learning
from neurocoach.learn.basket_worlds import WorldsDecoder, draw_worlds, select_by_worlds

CAL = np.asarray(SEED001_CONFUSION["P1"]) / 100.0
CAL = CAL / CAL.sum(axis=1, keepdims=True)


def _perfect(target):
    def decode(actions, rng):
        return np.clip(actions - target, -2, 2) + 2
    return decode


def test_hypotheses_are_confusion_rows_mixing_relative_and_position_readings():
    cfg = AdaptiveConfig(position_weights=(0.0, 1.0), concentrations=(10.0,), null_reading=False)
    means, conc = adaptive_hypotheses(CAL, cfg)
    assert means.shape == (5, 2, 5, 5) and conc.tolist() == [10.0, 10.0]
    np.testing.assert_allclose(means.sum(axis=-1), 1.0)
    smooth = (120 * CAL + 1) / 125
    # w = 0: the robot's position only, the same for every target
    for t in range(5):
        np.testing.assert_allclose(means[t, 0], smooth)
    # w = 1: error relative to the target; Right-4 read as Right-2
    np.testing.assert_allclose(means[0, 1, 4], smooth[4])
    np.testing.assert_allclose(means[3, 1, 3], smooth[2])
    np.testing.assert_allclose(means[3, 1, 0], smooth[0])  # Left-3 read as Left-2
    assert means.min() > 0  # nothing ruled out by a zero in the calibration


@pytest.mark.parametrize("action", ["info", "thompson"])
@pytest.mark.parametrize("target", [0, 3])
def test_adaptive_learner_finds_the_target_with_a_perfect_decoder(action, target):
    cfg = AdaptiveConfig(action=action)
    out = run_target_adaptive(_perfect(target), 40, CAL, cfg, np.random.default_rng(1))
    assert out.found(target).all() and out.steps.max() < 60
    step = out.steps[0]
    assert np.nansum(out.trace[step - 1, 0]) == pytest.approx(1.0)
    assert out.trace[step - 1, 0].max() >= 0.99
    assert np.isnan(out.trace[step:, 0]).all()


def test_adaptive_learner_does_not_invent_a_target_from_noise():
    def noise(actions, rng):
        return rng.integers(5, size=actions.shape[0])
    out = run_target_adaptive(noise, 200, CAL, AdaptiveConfig(), np.random.default_rng(2))
    # with classes independent of the action no basket may win often
    assert out.found(2).mean() < 0.35
    assert np.bincount(out.committed_basket + 1, minlength=6)[1:].max() < 0.5 * 200


def test_position_only_decoder_cannot_reveal_the_target():
    """A decoder that reads only where the robot went carries no target information."""
    def position(actions, rng):
        return actions.copy()
    cfg = AdaptiveConfig(position_weights=(0.0,), budget=60)
    out = run_target_adaptive(position, 20, CAL, cfg, np.random.default_rng(3))
    assert (out.committed_basket == -1).all()
    np.testing.assert_allclose(out.trace[-1], 0.2)


def test_adaptive_config_and_calibration_are_checked():
    with pytest.raises(InputError, match="action"):
        AdaptiveConfig(action="greedy")
    with pytest.raises(InputError):
        AdaptiveConfig(concentrations=(0.0,))
    with pytest.raises(InputError):
        AdaptiveConfig(position_weights=(1.5,))
    with pytest.raises(InputError, match="row"):
        run_target_adaptive(_perfect(0), 5, np.full((5, 5), 0.3), AdaptiveConfig(),
                            np.random.default_rng(0))
    with pytest.raises(InputError):
        run_target_adaptive(_perfect(0), 0, CAL, AdaptiveConfig(), np.random.default_rng(0))


def test_worlds_are_confusions_drawn_around_the_calibration():
    transfer, targets = draw_worlds(CAL, 300, np.random.default_rng(4))
    assert transfer.shape == (300, 5, 5) and targets.min() >= 0 and targets.max() <= 4
    np.testing.assert_allclose(transfer.sum(axis=2), 1.0)
    # the chosen basket is decoded Correct more often than any error basket on average
    rows = np.arange(300)
    at_target = transfer[rows, targets, 2].mean()
    elsewhere = np.mean([transfer[i, a, 2] for i in range(300) for a in range(5)
                         if a != targets[i]])
    assert at_target > elsewhere + 0.1
    decode = WorldsDecoder(transfer)
    classes = decode(np.full(300, 2), np.random.default_rng(5))
    assert classes.shape == (300,) and classes.min() >= 0 and classes.max() <= 4
    with pytest.raises(InputError, match="row"):
        draw_worlds(np.eye(5) * 0.5, 3, np.random.default_rng(0))


def test_worlds_selection_prefers_the_learner_that_uses_the_signal():
    def blind(decode, n, rng):  # Q-learning that never sees the decoded class
        return run_q_learning(lambda a, r: np.full(a.shape[0], 2), n, QLearningConfig(), rng)

    def adaptive(decode, n, rng):
        return run_target_adaptive(decode, n, CAL, AdaptiveConfig(), rng)

    best, scores = select_by_worlds(CAL, [("blind", blind), ("adaptive", adaptive)], 100,
                                    np.random.default_rng(6))
    assert best == "adaptive"
    assert scores["adaptive"]["success_share"] > scores["blind"]["success_share"] + 0.2
    with pytest.raises(InputError):
        select_by_worlds(CAL, [], 10, np.random.default_rng(0))


def test_the_null_reading_is_what_keeps_fixed_rows_from_committing_on_noise():
    def noise(actions, rng):
        return rng.integers(5, size=actions.shape[0])
    fixed = AdaptiveConfig(concentrations=(1e5,))
    guarded = run_target_adaptive(noise, 200, CAL, fixed, np.random.default_rng(2))
    assert (guarded.committed_basket >= 0).mean() < 0.05
    bare = run_target_adaptive(noise, 200, CAL, AdaptiveConfig(concentrations=(1e5,),
                                                               null_reading=False),
                               np.random.default_rng(2))
    assert (bare.committed_basket >= 0).mean() > 0.5
