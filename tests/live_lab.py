"""A virtual lab with faults, for the live tests: run as a script in its own process.

``python tests/live_lab.py PARADIGM --prefix P --suffix S --speed X --trials N
--faults JSON --report FILE`` plays :class:`~neurocoach.experiments.live.virtual_lab.VirtualLab`
under the stream prefix ``P`` (listening to the session's outputs with suffix ``S``),
and injects faults into chosen trials. ``--faults`` maps a served trial's index (the
lab's count of fixation cues or robot commands) to a fault:

``nan``           a NaN sample inside the trial's EEG window
``gap``           40 EEG samples dropped by the source inside the window
``unknown``       a marker the protocol does not know, during the trial
``no_release``    seed 000: neither the release marker nor the tracker's sample
``no_throw``      seed 000: the release marker but no tracker sample
``no_move``       seed 001: the move's onset marker never comes
``wrong_move``    seed 001: the screen shows another basket than commanded
``stall``         the EEG stops for 1.2 s of wall time at the window's end, then catches up
``eeg_drop``      the EEG outlet is destroyed for 0.4 s of wall time and restarted with
                  the same source id (the samples meanwhile are lost)
``markers_drop``  the marker outlet likewise

``--impostor`` first publishes an EEG stream with the lab's name but another source id.
The report (JSON, written when the lab ends) lists the faults injected and, for the
drops, when the outlet came back (local LSL clock).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from neurocoach.experiments.live.virtual_lab import VirtualLab

_STALL_S = 1.2
_DOWN_S = 0.4


class FaultyLab(VirtualLab):
    def __init__(self, *args, faults: dict[int, str] | None = None, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.faults = dict(faults or {})
        self.injected: list[dict] = []
        self._at: list[tuple[int, str]] = []  # (sample index, action) for the push loop
        self._down: dict[str, float] = {}  # outlet -> wall time it comes back
        self._infos: dict[str, object] = {}

    # ------------------------------------------------------------ the trials
    def _throw(self, made) -> None:
        rec, throw, cue_index = made
        served = self._served_of.pop(cue_index)
        start = max(cue_index, self._next + 1)
        super()._throw(made)
        fault = self.faults.get(served)
        if fault is None:
            return
        fs = self.sfreq_hz
        release = start + int(round(rec.events.release_s * fs))
        self._inject(served, fault, start, release, release + int(0.8 * fs),
                     go=start + int(round(rec.events.mpe_onset_s * fs)))

    def _simulate_throw(self, box, served, cue_index):
        self._served_of[cue_index] = served
        return super()._simulate_throw(box, served, cue_index)

    def _simulate_move(self, basket, judged, served, trial):
        basket, x, trial = super()._simulate_move(basket, judged, served, trial)
        return basket, x, (trial, served)

    def _move(self, made) -> None:
        basket, x, (trial, served) = made
        start = max(self._next + int(round(0.05 * self.sfreq_hz)), self._busy_until)
        super()._move((basket, x, trial))
        fault = self.faults.get(served)
        if fault is None:
            return
        onset = start + int(round(self.observer.stimulus_s * self.sfreq_hz))
        self._inject(served, fault, start, onset, onset + int(0.8 * self.sfreq_hz),
                     go=onset - int(0.3 * self.sfreq_hz))

    def _inject(self, served, fault, start, event, end, go) -> None:
        """Put ``fault`` into the trial whose EEG starts at ``start``."""
        self.injected.append({"served": served, "fault": fault})
        if fault == "nan":
            self._future[1, event - self._next - 5] = np.nan
        elif fault == "gap":
            self._at.append((event - 20, "gap"))
        elif fault == "unknown":
            self._schedule(go, "marker", "banana")
        elif fault in ("no_release", "no_throw"):
            self._events = [e for e in self._events if not (e[0] == event and (
                e[1] == "tracker" or (fault == "no_release" and e[2] == "release")))]
        elif fault == "no_move":
            self._events = [e for e in self._events if not str(e[2]).startswith("move/")
                            or e[0] != event]
        elif fault == "wrong_move":
            self._events = [(i, k, v if i != event or not str(v).startswith("move/") else
                             "move/" + str((int(v.split("/")[1]) + 1) % 5) + "/"
                             + v.split("/")[2]) for i, k, v in self._events]
        elif fault == "stall":  # before the window's last samples
            self._at.append((end - 10, "stall"))
        elif fault in ("eeg_drop", "markers_drop"):
            self._at.append((go, fault))
        else:
            raise ValueError(f"unknown fault {fault!r}")
        self._at.sort()

    # ------------------------------------------------------------ the streams
    def _open(self) -> None:
        self._served_of: dict[int, int] = {}
        super()._open()
        self._infos = {"eeg": self._eeg.get_sinfo(), "markers": self._markers.get_sinfo()}

    def _outlet(self, role: str):
        from mne_lsl.lsl import StreamInfo, StreamOutlet

        old = self._infos[role]
        info = StreamInfo(old.name, old.stype, old.n_channels, old.sfreq, old.dtype,
                          old.source_id)
        if role == "eeg":
            info.set_channel_names(old.get_channel_names())
            from neurocoach.experiments.live.common import timing_description

            timing_description(info, self.clock)
        return StreamOutlet(info, chunk_size=self.chunk if role == "eeg" else 1)

    def _push_chunk(self) -> None:  # the faults come at their sample, chunk by chunk
        now = time.monotonic()
        for role in list(self._down):
            if now >= self._down[role]:
                del self._down[role]
                setattr(self, "_eeg" if role == "eeg" else "_markers", self._outlet(role))
                from mne_lsl.lsl import local_clock

                self.injected.append({"restarted": role, "local_time_s": local_clock()})
        while self._at and self._at[0][0] <= self._next:
            _, action = self._at.pop(0)
            if action == "gap":
                self._ensure(40)
                self._future = self._future[:, 40:]
                self._next += 40
            elif action == "stall":
                time.sleep(_STALL_S)
            else:
                role = action.split("_")[0]
                outlet = self._eeg if role == "eeg" else self._markers
                outlet._del()
                setattr(self, "_eeg" if role == "eeg" else "_markers", _Dropped())
                self._down[role] = time.monotonic() + _DOWN_S
        super()._push_chunk()


class _Dropped:
    """An outlet that is gone: what is pushed meanwhile is lost."""

    def push_chunk(self, *args, **kwargs) -> None:
        pass

    def push_sample(self, *args, **kwargs) -> None:
        pass


def _impostor(prefix: str):
    from mne_lsl.lsl import StreamInfo, StreamOutlet

    info = StreamInfo(f"{prefix}-eeg", "EEG", 7, 200.0, "float32", "impostor")
    info.set_channel_names(["C3", "C4", "P3", "P4", "Fz", "Cz", "Pz"])
    outlet = StreamOutlet(info)
    outlet.push_chunk(np.ones((200, 7), np.float32))
    return outlet


def main() -> None:
    import faulthandler
    import signal

    faulthandler.register(signal.SIGUSR1)
    parser = argparse.ArgumentParser()
    parser.add_argument("paradigm")
    parser.add_argument("--prefix", required=True)
    parser.add_argument("--suffix", default="")
    parser.add_argument("--speed", type=float, default=20.0)
    parser.add_argument("--trials", type=int, default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--faults", default="{}")
    parser.add_argument("--impostor", action="store_true")
    parser.add_argument("--report", default=None)
    parser.add_argument("--max-wall-s", type=float, default=240.0)
    args = parser.parse_args()
    impostor = _impostor(args.prefix) if args.impostor else None
    lab = FaultyLab(args.paradigm, n_trials=args.trials, rng_seed=args.seed, speed=args.speed,
                    prefix=args.prefix, listen_suffix=args.suffix,
                    faults={int(k): v for k, v in json.loads(args.faults).items()})
    print("lab ready", flush=True)
    served = lab.run(max_wall_s=args.max_wall_s)
    del impostor
    if args.report:
        with open(args.report, "w") as f:
            json.dump({"served": served, "injected": lab.injected}, f)


if __name__ == "__main__":
    main()
