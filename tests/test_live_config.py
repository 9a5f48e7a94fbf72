"""The lab's YAML config: defaults are the virtual lab's; a bad key is one line naming it."""

import pytest

from neurocoach._validate import InputError
from neurocoach.bci.live.config import (
    LabConfig,
    Seed000Protocol,
    Seed001Protocol,
    load_lab_config,
    virtual_lab_streams,
)
from neurocoach.cli import main


def _write(tmp_path, text):
    path = tmp_path / "lab.yaml"
    path.write_text(text)
    return path


def test_no_file_is_the_virtual_lab():
    cfg = load_lab_config(None, "seed000")
    assert cfg.streams == virtual_lab_streams("seed000")
    assert (cfg.calibration_trials, cfg.online_trials) == (24, 16)
    assert isinstance(cfg.protocol, Seed000Protocol) and cfg.protocol.deadline_s == 0.65
    s1 = load_lab_config(None, "seed001", "paper")
    assert set(s1.streams) == {"eeg", "markers"} and isinstance(s1.protocol, Seed001Protocol)
    assert (s1.calibration_trials, s1.online_trials) == (600, 200)


def test_a_full_file_is_read_and_round_trips(tmp_path):
    path = _write(tmp_path, """
paradigm: seed000
streams:
  eeg:     {name: MyAmp, type: EEG, source_id: amp-1234, host: lab-pc}
  markers: {name: Stimulus, type: Markers, source_id: stim-1}
  tracker: {name: Kinect, type: MoCap, source_id: kinect-1}
channels: [C3, C4, P3, P4, Fz, Cz, Pz]
line_freq_hz: 60
calibration_trials: 200
online_trials: 360
protocol: {deadline_s: 0.5, iti_s: 1.0}
""")
    cfg = load_lab_config(path, "seed000")
    assert cfg.streams["eeg"].source_id == "amp-1234" and cfg.streams["eeg"].host == "lab-pc"
    assert cfg.channels == ("C3", "C4", "P3", "P4", "Fz", "Cz", "Pz")
    assert cfg.protocol == Seed000Protocol(deadline_s=0.5, iti_s=1.0)
    assert LabConfig.from_dict(cfg.to_dict()) == cfg
    # --trials overrides the file
    assert load_lab_config(path, "seed000", online_trials=7).online_trials == 7


@pytest.mark.parametrize("text, words", [
    ("paradigm: seed000\nbanana: 1\n", ["unknown key 'banana'", "calibration_trials"]),
    ("streams:\n  eeg: {name: A, type: EEG}\n", ["streams.eeg.source_id is missing",
                                                 "authentication"]),
    ("streams:\n  emg: {name: A, type: EMG, source_id: x}\n", ["streams: unknown key 'emg'"]),
    ("streams:\n  eeg: {name: A, type: EEG, source_id: x, port: 3}\n",
     ["streams.eeg: unknown key 'port'"]),
    ("streams:\n  eeg: {name: '', type: EEG, source_id: x}\n", ["streams.eeg", "name"]),
    ("protocol: {deadline_s: 0}\n", ["protocol.deadline_s", "0"]),
    ("protocol: {deadline: 0.5}\n", ["protocol: unknown key 'deadline'"]),
    ("line_freq_hz: 100\n", ["line_freq_hz", "[40, 70]"]),
    ("calibration_trials: 3\n", ["calibration_trials", "3"]),
    ("channels: [C3, C3]\n", ["distinct channel names"]),
    ("paradigm: seed001\n", ["paradigm 'seed001'", "runs 'seed000'"]),
    ("learner: sarsa\n", ["learner", "sarsa"]),
    ("- a\n- b\n", ["mapping"]),
    ("a: [1\n", ["not YAML", "line"]),
])
def test_a_bad_file_is_one_line_that_names_the_key(tmp_path, text, words):
    with pytest.raises(InputError) as err:
        load_lab_config(_write(tmp_path, text), "seed000")
    message = str(err.value)
    assert "\n" not in message and str(tmp_path / "lab.yaml") in message
    for word in words:
        assert word in message, message


def test_seed001_has_no_tracker(tmp_path):
    with pytest.raises(InputError, match="unknown key 'tracker'"):
        load_lab_config(_write(tmp_path, "streams:\n  tracker: {name: K, type: MoCap, "
                               "source_id: k}\n"), "seed001")


def test_the_cli_refuses_a_bad_config_before_it_creates_anything(tmp_path, capsys):
    path = _write(tmp_path, "protocol: {iti_s: -1}\n")
    out = tmp_path / "run"
    code = main(["live", "run", "--paradigm", "seed000", "--config", str(path),
                 "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "protocol.iti_s" in err
    assert not out.exists()


@pytest.mark.parametrize("args, words", [
    (["live", "run", "--paradigm", "seed003"], ["--paradigm", "seed003"]),
    (["live", "run", "--paradigm", "seed000", "--trials", "0"], ["--trials", "0"]),
    (["live", "virtual-lab", "--paradigm", "seed000", "--speed", "fast"], ["--speed", "fast"]),
    (["live", "replay", "/no/such/run"], ["/no/such/run", "no such directory"]),
])
def test_the_cli_refuses_bad_options_in_one_line(args, words, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    for word in words:
        assert word in err, err
