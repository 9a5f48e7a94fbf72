"""The lab's configuration: which streams to trust, which channels, the protocol's times.

A lab describes its set-up in a YAML file (``--config lab.yaml``); everything it leaves
out takes the virtual lab's default, so ``neurocoach live run`` with no file runs against
``neurocoach live virtual-lab``. A key the file does not know, or a value out of range,
is refused with one line that names it::

    paradigm: seed000
    streams:
      eeg:     {name: MyAmp, type: EEG, source_id: amp-1234, host: lab-pc}
      markers: {name: Stimulus, type: Markers, source_id: stim-1}
      tracker: {name: Kinect, type: MoCap, source_id: kinect-1}
    channels: [C3, C4, P3, P4, Fz, Cz, Pz]
    line_freq_hz: 50
    calibration_trials: 200
    online_trials: 360
    protocol: {deadline_s: 0.65, iti_s: 1.0}

Streams are pinned by ``source_id`` (and ``host`` when given): LSL has no
authentication, so the first stream with a matching name is never taken on trust.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from neurocoach._validate import InputError, check_float, check_int, check_option

__all__ = ["MIN_CALIBRATION", "PARADIGMS", "SIZES", "LabConfig", "Seed000Protocol",
           "Seed001Protocol", "StreamSpec", "load_lab_config", "virtual_lab_streams"]

PARADIGMS: tuple[str, ...] = ("seed000", "seed001")
SIZES: tuple[str, ...] = ("small", "paper")
#: The virtual lab's stream-name prefix.
VIRTUAL_LAB = "neurocoach-lab"


@dataclass(frozen=True)
class StreamSpec:
    """How to find one input stream: its name and type, pinned by source id and host.

    Attributes
    ----------
    name, type : str
    source_id : str
        Required: the loop never takes a stream on its name alone.
    host : str or None
        The sending machine's host name, when the lab pins it too.
    """

    name: str
    type: str
    source_id: str
    host: str | None = None

    def __post_init__(self) -> None:
        for key in ("name", "type", "source_id"):
            value = getattr(self, key)
            if not isinstance(value, str) or not value:
                raise InputError(f"streams: {key} must be a non-empty string; got {value!r}.",
                                 parameter=key)
        if self.host is not None and (not isinstance(self.host, str) or not self.host):
            raise InputError(f"streams: host must be a host name or left out; got "
                             f"{self.host!r}.", parameter="host")


@dataclass(frozen=True)
class Seed000Protocol:
    """Seed 000's online trial on the LSL clock (section III.A, Fig. 3(b)).

    Attributes
    ----------
    fixation_s : float
        The fixation cross before the go cue (the ERD/ERS rest window), s.
    mpe_s : float
        Motor planning and execution: the ERD/ERS window before the release, s.
    errp_window_s : float
        The wait for an ErrP after the release (seed 000: 800 ms).
    deadline_s : float
        The decision is due this long after the ErrP window's last sample (650 ms).
    iti_s : float
        Rest between a decision and the next fixation cross, s.
    release_timeout_s : float
        A trial whose release does not come this long after the go cue is excluded.
    """

    fixation_s: float = 1.0
    mpe_s: float = 1.0
    errp_window_s: float = 0.8
    deadline_s: float = 0.65
    iti_s: float = 0.5
    release_timeout_s: float = 3.0

    def __post_init__(self) -> None:
        for name in ("fixation_s", "mpe_s", "errp_window_s", "iti_s", "release_timeout_s"):
            check_float(f"protocol.{name}", getattr(self, name), min_value=0.0,
                        max_value=60.0, min_inclusive=False)
        check_float("protocol.deadline_s", self.deadline_s, min_value=0.0, max_value=10.0,
                    min_inclusive=False)


@dataclass(frozen=True)
class Seed001Protocol:
    """Seed 001's online trial: the robot moves to a basket, the ErrP follows.

    Attributes
    ----------
    epoch_tmin_s, epoch_tmax_s : float
        The epoch around the move's onset the decoder takes (its features: 0.15-0.7 s).
    deadline_s : float
        The decision is due this long after the epoch's last sample, s.
    move_interval_s : float
        From one move's onset to the next command, s (seed 001: 2 s a movement).
    move_timeout_s : float
        A commanded move whose onset marker does not come within this is excluded.
    """

    epoch_tmin_s: float = -0.2
    epoch_tmax_s: float = 0.8
    deadline_s: float = 0.5
    move_interval_s: float = 2.0
    move_timeout_s: float = 4.0

    def __post_init__(self) -> None:
        check_float("protocol.epoch_tmin_s", self.epoch_tmin_s, min_value=-2.0, max_value=0.15)
        check_float("protocol.epoch_tmax_s", self.epoch_tmax_s, min_value=0.7, max_value=3.0)
        check_float("protocol.deadline_s", self.deadline_s, min_value=0.0, max_value=10.0,
                    min_inclusive=False)
        check_float("protocol.move_interval_s", self.move_interval_s,
                    min_value=self.epoch_tmax_s + self.deadline_s, max_value=60.0)
        check_float("protocol.move_timeout_s", self.move_timeout_s, min_value=0.1,
                    max_value=60.0)


#: paradigm -> size -> (calibration trials, online trials)
TRIALS: dict[str, dict[str, tuple[int, int]]] = {
    # small: a couple of minutes at --speed 1; paper: one participant's seed sessions
    # (seed 000: 18,000 calibration throws and 10 x 36 x 50 online ones over ten experts;
    # seed 001: 12 runs of 50 movements, then the 200-step budget of a learner)
    "seed000": {"small": (24, 16), "paper": (1800, 1800)},
    "seed001": {"small": (30, 30), "paper": (600, 200)},
}
#: The fewest calibration trials: seed 000's 5-fold CV needs 5 hits and 5 misses; seed
#: 001's 5 moves to each of its 5 baskets.
MIN_CALIBRATION: dict[str, int] = {"seed000": 10, "seed001": 25}
_CHANNELS = {
    "seed000": ("C3", "C4", "P3", "P4", "Fz", "Cz", "Pz"),
    "seed001": None,  # the seed's 32 (neurocoach.eeg.simulate_seed001.SEED001_CHANNELS)
}


def virtual_lab_streams(paradigm: str, prefix: str = VIRTUAL_LAB) -> dict[str, StreamSpec]:
    """The streams ``neurocoach live virtual-lab`` publishes for a paradigm."""
    check_option("paradigm", paradigm, PARADIGMS)
    out = {"eeg": StreamSpec(f"{prefix}-eeg", "EEG", f"{prefix}-eeg"),
           "markers": StreamSpec(f"{prefix}-markers", "Markers", f"{prefix}-markers")}
    if paradigm == "seed000":
        out["tracker"] = StreamSpec(f"{prefix}-tracker", "MoCap", f"{prefix}-tracker")
    return out


@dataclass(frozen=True)
class LabConfig:
    """Everything a live session needs to know about the lab.

    Attributes
    ----------
    paradigm : {"seed000", "seed001"}
    size : {"small", "paper"}
        The default trial counts (:data:`TRIALS`).
    streams : dict of str to StreamSpec
        ``eeg``, ``markers`` and, for seed 000, ``tracker``.
    channels : tuple of str or None
        The EEG channels the detectors take, in order (picked from the stream by
        name); None: the paradigm's (seed 000's 7, seed 001's 32).
    line_freq_hz : float
    calibration_trials, online_trials : int
    protocol : Seed000Protocol or Seed001Protocol
    stream_timeout_s : float
        How long to wait for the streams when the session starts.
    lost_after_s : float
        A stream that sends nothing this long is lost (the loop waits for it to return).
    learner : {"q_learning", "target_adaptive"}
        Seed 001's online learner: the seed's Q-learning or our adaptive target
        learner (seed 000's is always the SAPM's automaton).
    decoder : {"ours", "seed"}
        The detectors: seed 000's pair or ours (ours by default: the seed's are near
        chance on plausible simulated people, see the seed 000 page); seed 001's
        AdaBoost over functional trees or our shrinkage LDA on the same features.
    """

    paradigm: str
    size: str = "small"
    streams: dict[str, StreamSpec] = field(default_factory=dict)
    channels: tuple[str, ...] | None = None
    line_freq_hz: float = 50.0
    calibration_trials: int = 0
    online_trials: int = 0
    protocol: Seed000Protocol | Seed001Protocol | None = None
    stream_timeout_s: float = 30.0
    lost_after_s: float = 0.5
    learner: str = "q_learning"
    decoder: str = "ours"

    def __post_init__(self) -> None:
        check_option("paradigm", self.paradigm, PARADIGMS)
        check_option("size", self.size, SIZES)
        calibration, online = TRIALS[self.paradigm][self.size]
        if not self.calibration_trials:
            object.__setattr__(self, "calibration_trials", calibration)
        if not self.online_trials:
            object.__setattr__(self, "online_trials", online)
        check_int("calibration_trials", self.calibration_trials,
                  min_value=MIN_CALIBRATION[self.paradigm], max_value=100_000)
        check_int("online_trials", self.online_trials, min_value=1, max_value=1_000_000)
        if not self.streams:
            object.__setattr__(self, "streams", virtual_lab_streams(self.paradigm))
        needed = set(virtual_lab_streams(self.paradigm))
        if set(self.streams) != needed:
            raise InputError(f"streams must name exactly {sorted(needed)} for "
                             f"{self.paradigm}; got {sorted(self.streams)}.",
                             parameter="streams")
        if self.channels is not None:
            channels = tuple(self.channels)
            if not channels or len(set(channels)) != len(channels) or not all(
                    isinstance(c, str) and c for c in channels):
                raise InputError(f"channels must be distinct channel names; got "
                                 f"{list(channels)}.", parameter="channels")
            object.__setattr__(self, "channels", channels)
        check_float("line_freq_hz", self.line_freq_hz, min_value=40.0, max_value=70.0)
        want = Seed000Protocol if self.paradigm == "seed000" else Seed001Protocol
        if self.protocol is None:
            object.__setattr__(self, "protocol", want())
        elif not isinstance(self.protocol, want):
            raise InputError(f"protocol must be a {want.__name__} for {self.paradigm}.",
                             parameter="protocol")
        check_float("stream_timeout_s", self.stream_timeout_s, min_value=0.1, max_value=3600)
        check_float("lost_after_s", self.lost_after_s, min_value=0.05, max_value=60)
        check_option("learner", self.learner, ("q_learning", "target_adaptive"))
        check_option("decoder", self.decoder, ("ours", "seed"))

    def pick_channels(self, default: tuple[str, ...]) -> tuple[str, ...]:
        """The channels to take: the config's, else the paradigm's ``default``."""
        return self.channels or _CHANNELS[self.paradigm] or default

    def to_dict(self) -> dict[str, Any]:
        """JSON: every field (``live.json``'s ``config``)."""
        out = dataclasses.asdict(self)
        out["channels"] = None if self.channels is None else list(self.channels)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any], *, where: str = "lab.yaml") -> LabConfig:
        """A config from parsed YAML or a stored ``config``; one line for a bad key."""
        if not isinstance(data, dict):
            raise InputError(f"{where}: must hold a mapping of keys to values; got "
                             f"{type(data).__name__}.")
        known = {f.name for f in dataclasses.fields(cls)}
        _unknown(data, known, where)
        if "paradigm" not in data:
            raise InputError(f"{where}: paradigm is missing; give seed000 or seed001.")
        paradigm = check_option(f"{where}: paradigm", data["paradigm"], PARADIGMS)
        kwargs = dict(data)
        if "streams" in data:
            streams = data["streams"]
            if not isinstance(streams, dict):
                raise InputError(f"{where}: streams must map eeg, markers"
                                 f"{', tracker' if paradigm == 'seed000' else ''} to streams.")
            defaults = virtual_lab_streams(paradigm)
            _unknown(streams, set(defaults), f"{where}: streams")
            built = dict(defaults)
            for key, spec in streams.items():
                if not isinstance(spec, dict):
                    raise InputError(f"{where}: streams.{key} must be a mapping (name, type, "
                                     "source_id, host).")
                _unknown(spec, {f.name for f in dataclasses.fields(StreamSpec)},
                         f"{where}: streams.{key}")
                if "source_id" not in spec:
                    raise InputError(f"{where}: streams.{key}.source_id is missing; pin every "
                                     "stream by its source id (LSL has no authentication).")
                try:
                    built[key] = StreamSpec(**{**dataclasses.asdict(defaults[key]), **spec})
                except InputError as err:
                    raise InputError(f"{where}: streams.{key}: {err}",
                                     parameter=err.parameter) from None
            kwargs["streams"] = built
        if "protocol" in data:
            protocol = data["protocol"]
            want = Seed000Protocol if paradigm == "seed000" else Seed001Protocol
            if not isinstance(protocol, dict):
                raise InputError(f"{where}: protocol must be a mapping of "
                                 f"{sorted(f.name for f in dataclasses.fields(want))}.")
            _unknown(protocol, {f.name for f in dataclasses.fields(want)}, f"{where}: protocol")
            try:
                kwargs["protocol"] = want(**protocol)
            except InputError as err:
                raise InputError(f"{where}: {err}", parameter=err.parameter) from None
        try:
            return cls(**kwargs)
        except InputError as err:
            raise InputError(f"{where}: {err}", parameter=err.parameter) from None
        except TypeError as err:
            raise InputError(f"{where}: {err}") from None


def _unknown(data: dict, known: set[str], where: str) -> None:
    for key in data:
        if key not in known:
            raise InputError(f"{where}: unknown key {key!r}; the keys are "
                             f"{', '.join(sorted(known))}.")


def load_lab_config(path: str | Path | None, paradigm: str, size: str = "small",
                    **overrides: Any) -> LabConfig:
    """The session's config: ``path`` (YAML) if given, the virtual lab's otherwise.

    ``paradigm`` and ``size`` come from the command line; a file that names another
    paradigm is refused. ``overrides`` (not None) replace fields, e.g.
    ``online_trials`` from ``--trials``.
    """
    data: dict[str, Any] = {"paradigm": paradigm, "size": size}
    where = "lab config"
    if path is not None:
        path = Path(path)
        where = str(path)
        try:
            loaded = yaml.safe_load(path.read_text())
        except OSError as err:
            raise InputError(f"{path}: cannot read the lab config ({err.strerror}).") from None
        except yaml.YAMLError as err:
            line = getattr(getattr(err, "problem_mark", None), "line", None)
            raise InputError(f"{path}: not YAML"
                             f"{'' if line is None else f' (line {line + 1})'}; fix the "
                             "file.") from None
        if loaded is None:
            loaded = {}
        if not isinstance(loaded, dict):
            raise InputError(f"{path}: must hold a mapping of keys to values; got "
                             f"{type(loaded).__name__}.")
        if "paradigm" in loaded and loaded["paradigm"] != paradigm:
            raise InputError(f"{path}: paradigm {loaded['paradigm']!r}, but the command "
                             f"runs {paradigm!r}; make them agree.")
        data.update(loaded)
    data.update({k: v for k, v in overrides.items() if v is not None})
    return LabConfig.from_dict(data, where=where)
