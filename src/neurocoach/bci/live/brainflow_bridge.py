"""A BrainFlow board published as an LSL EEG stream, its time stamps on the LSL clock.

BrainFlow (``pip install 'neurocoach[brainflow]'``) reads some thirty boards (OpenBCI,
Muse, g.tec Unicorn, ...) and a synthetic one. :class:`BrainFlowBridge` starts a board's
stream and republishes its EEG rows as an LSL outlet, so a board is a source like any
amplifier: the session pins it by source id, the recorder writes it to the XDF and a
replay plays it back, all unchanged.

Time: BrainFlow stamps each sample on the host's wall clock (``time.time()``, its
timestamp row); LSL stamps on ``local_clock()``. Each chunk is moved by the offset
between the two clocks, read back to back at the pull (a wall-clock step, such as an
NTP correction, moves it too: the session's clock monitor reports it). Units: BrainFlow
gives EEG in microvolts; the stream carries volts, as the virtual lab's does.

Written by hand: a loop of BrainFlow's ``get_board_data`` and mne-lsl's ``push_chunk``;
neither library bridges the two. On Python 3.11 BrainFlow imports ``pkg_resources``,
which setuptools 81 removed: the extra pins ``setuptools<81``.
"""

from __future__ import annotations

import logging
import threading
import time
import warnings

import numpy as np

from neurocoach._validate import InputError, check_float

__all__ = ["BOARDS", "BrainFlowBridge"]

logger = logging.getLogger(__name__)

#: Board names the command line takes (any BrainFlow board id works from Python).
BOARDS = {"synthetic": -1, "cyton": 0, "ganglion": 1, "cyton-daisy": 2, "unicorn": 8,
          "muse-s": 21, "muse-2": 22}


def _brainflow():
    try:
        from brainflow.board_shim import BoardShim, BrainFlowInputParams
    except ImportError as err:  # not installed, or the pkg_resources trap
        raise InputError(f"BrainFlow cannot be imported ({err}); install it with pip install "
                         "'neurocoach[brainflow]' (which pins setuptools<81 for it).") from None
    return BoardShim, BrainFlowInputParams


class BrainFlowBridge:
    """Stream a BrainFlow board as LSL.

    Parameters
    ----------
    board : str or int
        A name of :data:`BOARDS` or a BrainFlow board id.
    serial_port : str, optional
        The board's serial port (Cyton, Ganglion's dongle...).
    source_id : str, optional
        The LSL source id (default ``brainflow-<board>``); the lab config pins it.
    period_s : float
        How often the board's buffer is read and pushed, s.

    Attributes
    ----------
    sfreq_hz : float
    channels : list of str
        The EEG rows' names (BrainFlow's, or ``EEG1``... for a board without names).
    """

    def __init__(self, board: str | int = "synthetic", serial_port: str | None = None,
                 source_id: str | None = None, period_s: float = 0.02) -> None:
        if isinstance(board, str):
            if board not in BOARDS:
                raise InputError(f"--board must be one of {', '.join(sorted(BOARDS))}; got "
                                 f"{board!r}.")
            self.board_id = BOARDS[board]
        else:
            self.board_id = int(board)
        self.name = board if isinstance(board, str) else f"board{board}"
        self.serial_port = serial_port
        self.source_id = source_id or f"brainflow-{self.name}"
        self.period_s = check_float("period_s", period_s, min_value=0.001, max_value=1.0)
        self.stop_event = threading.Event()
        self.n_pushed = 0
        self._board = None
        self._outlet = None

    def open(self) -> None:
        """Start the board's stream and create the LSL outlet."""
        from mne_lsl.lsl import StreamInfo, StreamOutlet

        BoardShim, BrainFlowInputParams = _brainflow()
        params = BrainFlowInputParams()
        if self.serial_port:
            params.serial_port = self.serial_port
        with warnings.catch_warnings():  # its first call imports pkg_resources, which warns
            warnings.simplefilter("ignore", UserWarning)
            BoardShim.disable_board_logger()
        self.sfreq_hz = float(BoardShim.get_sampling_rate(self.board_id))
        self._eeg_rows = list(BoardShim.get_eeg_channels(self.board_id))
        self._time_row = int(BoardShim.get_timestamp_channel(self.board_id))
        try:
            self.channels = list(BoardShim.get_eeg_names(self.board_id))
        except Exception:  # noqa: BLE001 (a board without names: BrainFlow raises)
            self.channels = [f"EEG{k + 1}" for k in range(len(self._eeg_rows))]
        board = BoardShim(self.board_id, params)
        try:
            board.prepare_session()
            board.start_stream()
        except Exception as err:  # noqa: BLE001 (BrainFlowError: no board, busy port...)
            raise InputError(f"BrainFlow board {self.name!r} did not start ({err}); check it "
                             "is on and its --serial-port.") from None
        self._board = board
        info = StreamInfo(f"BrainFlow-{self.name}", "EEG", len(self._eeg_rows), self.sfreq_hz,
                          "float32", self.source_id)
        info.set_channel_names(self.channels)
        info.set_channel_units("volts")
        self._outlet = StreamOutlet(info)

    def pump(self) -> int:
        """Push what the board has buffered since the last call; returns the sample count."""
        from mne_lsl.lsl import local_clock

        data = self._board.get_board_data()  # (n_rows, n_samples), emptied
        if data.shape[1] == 0:
            return 0
        offset = local_clock() - time.time()  # wall clock -> LSL clock, back to back
        stamps = data[self._time_row] + offset
        x = np.ascontiguousarray(data[self._eeg_rows].T * 1e-6, dtype=np.float32)
        self._outlet.push_chunk(x, timestamp=stamps)
        self.n_pushed += data.shape[1]
        return data.shape[1]

    def run(self) -> None:
        """Pump until :attr:`stop_event` is set, then close (blocking)."""
        try:
            while not self.stop_event.wait(self.period_s):
                self.pump()
        finally:
            self.close()

    def close(self) -> None:
        """Stop the board's stream and release it; destroy the outlet."""
        board, self._board = self._board, None
        if board is not None:
            try:
                board.stop_stream()
            finally:
                board.release_session()
        self._outlet = None
