"""Seed 001's simulation path: transfer sessions, the decoder, the pool, seed001.json."""

import dataclasses
import json

import numpy as np
import pytest

from neurocoach._validate import InputError
from neurocoach.eeg.simulate_seed001 import SEED001_DEFAULT, simulate_seed001
from neurocoach.experiments.seed001 import simulation as ss
from neurocoach.experiments.seed001 import study as s1

LOUD = dataclasses.replace(SEED001_DEFAULT, snr=8.0)


def _basket_epochs(raw, picks, t0_s, t1_s):
    """Mean of channels ``picks`` over ``t0_s..t1_s`` after each stimulus, per basket."""
    fs = raw.info["sfreq"]
    data = raw.get_data(picks=picks)
    out = {b: [] for b in range(5)}
    for onset, desc in zip(raw.annotations.onset, raw.annotations.description, strict=True):
        if desc.startswith("basket"):
            b = int(desc.split("/")[0][len("basket"):]) - 1
            i0, i1 = int(round((onset + t0_s) * fs)), int(round((onset + t1_s) * fs))
            out[b].append(data[:, i0:i1].mean())
    return {b: np.mean(v) for b, v in out.items()}


def test_transfer_session_labels_errors_relative_to_the_chosen_basket():
    raw = ss.simulate_transfer_session(np.random.default_rng(0), LOUD, 1, n_trials=1)
    labels = [d for d in raw.annotations.description if d != "countdown"]
    assert len(labels) == 50
    for d in labels:
        basket, error = d.split("/")
        assert int(error[len("error"):]) == int(basket[len("basket"):]) - 1
    counts = np.bincount([int(d.split("/")[0][6:]) - 1 for d in labels], minlength=5)
    assert counts.tolist() == [10] * 5  # balanced within a trial
    again = ss.simulate_transfer_session(np.random.default_rng(0), LOUD, 1, n_trials=1)
    np.testing.assert_array_equal(raw.get_data(), again.get_data())


def test_error_potential_follows_the_chosen_basket_and_the_eyes_follow_the_robot():
    quiet_eyes = dataclasses.replace(LOUD, blink_rate_sequence_hz=0.0)
    left = ss.simulate_transfer_session(np.random.default_rng(1), quiet_eyes, 1, n_trials=2)
    right = ss.simulate_transfer_session(np.random.default_rng(2), quiet_eyes, 5, n_trials=2)
    # the N3 negativity at Cz (0.35-0.45 s) marks the error relative to the chosen basket
    cz_left = _basket_epochs(left, ["Cz"], 0.35, 0.45)
    cz_right = _basket_epochs(right, ["Cz"], 0.35, 0.45)
    assert cz_left[4] < cz_left[0] - 10e-6  # basket 5 is a large error when 1 is chosen
    assert cz_right[0] < cz_right[4] - 10e-6  # and basket 1 when 5 is chosen
    # the saccade (0.3-0.45 s) at F7 follows where the robot went, whatever was chosen
    for raw in (left, right):
        f7 = _basket_epochs(raw, ["F7"], 0.3, 0.45)
        assert f7[0] > f7[2] + 10e-6 > f7[4] + 20e-6


def test_transfer_session_refuses_bad_input():
    rng = np.random.default_rng(0)
    for target in (0, 6):
        with pytest.raises(InputError, match="chosen_basket"):
            ss.simulate_transfer_session(rng, LOUD, target, n_trials=1)
    with pytest.raises(InputError, match="Seed001Params"):
        ss.simulate_transfer_session(rng, object(), 1, n_trials=1)
    with pytest.raises(InputError, match="participant"):
        ss.simulate_participant("P3", "small", 0)
    with pytest.raises(InputError, match="target"):
        ss.simulate_participant("P1", "small", 0, chosen_basket=9)


def test_pool_decoder_draws_without_reuse_until_a_pool_is_spent():
    pools = [np.array([0, 1, 2]), np.array([3]), np.array([4, 4]), np.array([2]), np.array([1])]
    dec = ss.PoolDecoder(pools, 4, np.random.default_rng(0))
    first = np.stack([dec(np.zeros(4, dtype=int), None) for _ in range(3)])
    for run in range(4):  # each run saw the whole pool of basket 1 once
        assert sorted(first[:, run].tolist()) == [0, 1, 2]
    assert dec.reused == 0
    fourth = dec(np.zeros(4, dtype=int), None)
    assert dec.reused == 4 and set(fourth.tolist()) <= {0, 1, 2}
    np.testing.assert_array_equal(dec(np.full(4, 2), None), [4, 4, 4, 4])
    with pytest.raises(InputError):
        ss.PoolDecoder(pools[:4], 4, np.random.default_rng(0))
    with pytest.raises(InputError):
        ss.PoolDecoder([np.array([], dtype=int)] + pools[1:], 4, np.random.default_rng(0))


@pytest.fixture(scope="module")
def tiny_decoder():
    raw = simulate_seed001(np.random.default_rng(3), LOUD, n_runs=2)
    return ss.train_decoder(raw, np.random.default_rng(4))


def test_decoder_is_cross_validated_and_refuses_another_channel_set(tiny_decoder):
    decoder, confusion = tiny_decoder
    np.testing.assert_allclose(confusion.sum(axis=1), 1.0)
    assert np.trace(confusion) / 5 > 0.3  # above the 0.2 of chance at this SNR
    raw = ss.simulate_transfer_session(np.random.default_rng(5), LOUD, 3, n_trials=1)
    X, baskets, channels = ss.transfer_epochs(raw, decoder)
    assert X.shape == (50, 32, decoder.n_times) and set(baskets.tolist()) == set(range(5))
    classes = ss.decode_epochs(decoder, X, channels)
    assert classes.shape == (50,) and classes.min() >= 0 and classes.max() <= 4
    with pytest.raises(InputError, match="trained on 32 channels"):
        ss.decode_epochs(decoder, X[:, :30], channels[:30])
    with pytest.raises(InputError, match="trained on"):
        ss.decode_epochs(decoder, X[:, ::-1], channels[::-1])


def test_simulation_path_writes_what_the_issue_asks_for(tmp_path):
    config = s1.Seed001Config(runs=20, sim_runs=12, sim_calibration_trials=2,
                              sim_transfer_trials=1, selection_worlds=10,
                              participants=("P2",))
    done = []
    s1.run(tmp_path, config, rng_seed=1, advance=done.append)
    assert sum(done) == s1.progress_total(config)  # the bar ends at its total
    results = json.loads((tmp_path / s1.RESULTS_FILENAME).read_text())
    sim = results["simulation"]
    assert sim["built"] is True and list(sim["participants"]) == ["P2"]
    part = sim["participants"]["P2"]
    assert part["chosen_basket"] == 1
    for key in ("confusion", "transfer_confusion"):
        m = np.asarray(part[key])
        assert m.shape == (5, 5) and (m >= 0).all()
        np.testing.assert_allclose(m.sum(axis=1), 1.0)
    assert part["pool_sizes"] == [10] * 5 and part["n_transfer_epochs"] == 50
    assert part["n_calibration_epochs"] == 100
    assert set(part["learners"]) == set(s1.LEARNERS)
    for r in part["learners"].values():
        assert {"success_share", "median_steps", "runs", "budget"} <= set(r)
        assert r["runs"] == 12 and r["budget"] == 200
    assert part["new_learner"] in s1.ADAPTIVE_LEARNERS and "met" in part["goal"]
    assert (tmp_path / sim["figures"]["P2"]["file"]).stat().st_size > 1000
    assert results["config"]["sim_calibration_trials"] == 2
    assert (tmp_path / part["decoder_file"]).stat().st_size > 1000
    assert part["confusion_source"].startswith("10-fold")
    for key in ("replay", "rng_seed", "versions", "seed_reported"):
        assert key in results


def test_config_refuses_bad_simulation_settings():
    with pytest.raises(InputError, match="sim_target"):
        s1.Seed001Config(sim_target=6)
    with pytest.raises(InputError, match="sim_runs"):
        s1.Seed001Config(sim_runs=0)
    with pytest.raises(InputError, match="sim_calibration_trials"):
        s1.Seed001Config(sim_calibration_trials=1)
    with pytest.raises(InputError, match="participant"):
        s1.Seed001Config(participants=("P1", "Q"))


def test_saved_decoder_round_trips_and_a_given_decoder_is_used_untrained(tiny_decoder, tmp_path):
    decoder, _ = tiny_decoder
    path = ss.save_trained_decoder(tmp_path / "dec", decoder)
    loaded = ss.load_trained_decoder(path)
    assert loaded.channels == decoder.channels and loaded.n_times == decoder.n_times
    assert loaded.epoch_tmin_s == decoder.epoch_tmin_s
    raw = ss.simulate_transfer_session(np.random.default_rng(6), LOUD, 2, n_trials=1)
    X, _, channels = ss.transfer_epochs(raw, decoder)
    np.testing.assert_array_equal(ss.decode_epochs(loaded, X, channels),
                                  ss.decode_epochs(decoder, X, channels))
    config = s1.Seed001Config(runs=5, sim_runs=5, sim_calibration_trials=2,
                              sim_transfer_trials=1, selection_worlds=5,
                              participants=("P1",), decoder_path=str(path))
    summary, _, used = s1.simulation_participant("P1", config, 0)
    assert summary["confusion_source"] == "held-out predictions of the given decoder"
    np.testing.assert_allclose(np.sum(summary["confusion"], axis=1), 1.0)
    assert used.pipeline is not decoder.pipeline and used.channels == decoder.channels


def test_cli_refuses_a_decoder_trained_on_another_channel_set(tiny_decoder, tmp_path, capsys):
    from neurocoach.cli import main
    from neurocoach.eeg.persistence import save_detector

    decoder, _ = tiny_decoder
    other = save_detector(tmp_path / "other", decoder.pipeline, channels=decoder.channels[:30],
                          sfreq_hz=256.0, task="errp5")
    bad = tmp_path / "bad"
    code = main(["experiment", "seed001", "--participant", "P1", "--decoder", str(other),
                 "--out", str(bad)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "trained on channels" in err[0]
    assert not bad.exists()
    good = ss.save_trained_decoder(tmp_path / "good", decoder)
    code = main(["experiment", "seed001", "--decoder", str(good), "--out", str(bad)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--participant" in err[0]
    assert not bad.exists()
