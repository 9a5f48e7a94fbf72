"""What the loop publishes: decisions, protocol cues and the robot's moves, as LSL markers.

Four string marker streams, each one JSON object (or one cue word) per sample, so that a
lab's other software can react to the session:

=========================  ==========================================================
stream (type ``Markers``)  one sample per
=========================  ==========================================================
``neurocoach-decisions``   decided or excluded trial: ``{"trial", "phase", "decision",
                           "reward", "latency_ms", "deadline_met", "excluded",
                           "reason"}``; at the end ``{"event": "complete"}``
``neurocoach-cues``        protocol cue the participant's screen should draw:
                           ``state/<k>``, ``fixation``, ``go``, ``feedback/hit``,
                           ``feedback/miss``, ``feedback/none``; at the end
                           ``complete``. Stamped on the EEG stream's time base
                           (the local clock for an amplifier, the virtual lab's
                           own time above ``--speed 1``), state, fixation and go ahead
``neurocoach-robot``       robot command: ``{"move": <target>, "trial": k}``, ``{"halt":
                           reason}``
``neurocoach-screen``      cue the participant's screen drew, stamped when its frame
                           showed it: ``{"id": k, "drawn": <cue or move>}``
=========================  ==========================================================

A ``suffix`` keeps a replay's streams apart from the lab's (``neurocoach-decisions-replay``).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

__all__ = ["MarkerOutlet", "output_streams"]


def output_streams(suffix: str = "") -> dict[str, str]:
    """The four output stream names (with ``suffix``): role -> name."""
    return {role: f"neurocoach-{role}{suffix}"
            for role in ("decisions", "cues", "robot", "screen")}


class MarkerOutlet:
    """One string marker outlet, its source id equal to its name.

    Parameters
    ----------
    name : str
    describe : callable, optional
        Writes into the stream's description before the outlet opens (the cues declare
        the EEG's time base, on which they are stamped).
    """

    def __init__(self, name: str, describe: Callable[[Any], None] | None = None) -> None:
        from mne_lsl.lsl import StreamInfo, StreamOutlet

        self.name = name
        info = StreamInfo(name, "Markers", 1, 0.0, "string", name)
        if describe is not None:
            describe(info)
        self._outlet = StreamOutlet(info)

    def push(self, value: str | dict[str, Any], timestamp: float | None = None) -> float:
        """Push one marker (a dict goes as compact JSON); returns its time stamp."""
        from mne_lsl.lsl import local_clock

        text = value if isinstance(value, str) else json.dumps(value, separators=(",", ":"),
                                                               sort_keys=True)
        stamp = local_clock() if timestamp is None else float(timestamp)
        self._outlet.push_sample([text], timestamp=stamp)
        return stamp

    def wait_for_consumers(self, timeout_s: float) -> bool:
        """Wait until something listens to the stream; whether it does."""
        return bool(self._outlet.wait_for_consumers(timeout_s))

    def close(self) -> None:
        """Destroy the outlet (listeners see the stream end)."""
        self._outlet = None
