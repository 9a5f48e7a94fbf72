"""A BrainFlow board as the lab's EEG stream: its synthetic board, through a pinned inlet."""

import threading
import time
import uuid

import numpy as np
import pytest

pytest.importorskip("brainflow")  # the [brainflow] extra; make install has it

from mne_lsl.lsl import local_clock  # noqa: E402

from neurocoach.bci.live.brainflow_bridge import BrainFlowBridge  # noqa: E402
from neurocoach.bci.live.config import StreamSpec  # noqa: E402
from neurocoach.bci.live.streams import PinnedInlet  # noqa: E402
from neurocoach.cli import main  # noqa: E402


@pytest.fixture
def bridge():
    bridge = BrainFlowBridge("synthetic", source_id=f"bf-{uuid.uuid4().hex[:8]}")
    bridge.open()
    thread = threading.Thread(target=bridge.run, daemon=True)
    thread.start()
    yield bridge
    bridge.stop_event.set()
    thread.join(timeout=5.0)


def test_the_synthetic_board_arrives_as_eeg_on_the_lsl_clock(bridge):
    from brainflow.board_shim import BoardIds, BoardShim

    board_id = BoardIds.SYNTHETIC_BOARD.value
    inlet = PinnedInlet("eeg", StreamSpec(f"BrainFlow-{bridge.name}", "EEG", bridge.source_id),
                        timeout_s=10.0)
    inlet.connect()
    try:
        inlet.flush()
        chunks, stamps = [], []
        end = time.monotonic() + 1.5
        while time.monotonic() < end:
            x, t = inlet.pull()
            if len(t):
                chunks.append(x)
                stamps.append(t)
            time.sleep(0.01)
        now = local_clock()
        info = inlet.info
    finally:
        inlet.close()
    x, t = np.concatenate(chunks), np.concatenate(stamps)
    assert info.sfreq == BoardShim.get_sampling_rate(board_id) == bridge.sfreq_hz
    assert info.get_channel_names() == BoardShim.get_eeg_names(board_id)
    assert x.shape[1] == len(BoardShim.get_eeg_channels(board_id))
    # 1.5 s of a 250 Hz board: about 375 samples, evenly stamped on the LSL clock
    assert 250 <= len(t) <= 500
    assert np.all(np.diff(t) > 0)
    assert abs(np.median(np.diff(t)) * bridge.sfreq_hz - 1.0) < 0.05
    assert 0.0 <= now - t[-1] < 0.5  # wall-clock stamps moved onto local_clock()
    # microvolts in, volts out: the synthetic board's EEG is tens to hundreds of uV
    assert np.isfinite(x).all() and 1e-6 < np.abs(x).max() < 1e-2


def test_an_unknown_board_is_one_line(capsys):
    assert main(["live", "brainflow", "--board", "banana"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--board" in err[0] and "synthetic" in err[0]
