"""Seed 000 online: experts throw at the box, ERD/ERS gates, an ErrP decides, the SAPM learns.

The trial (seed 000, section III.A, Fig. 3(b)), on the LSL clock:

1. the loop cues the box's state (``state/<k>``), then the fixation cross and, after
   ``fixation_s``, the go cue (``neurocoach-cues``); the participant's screen draws
   them and stamps ``fixation`` and ``go`` on the lab's marker stream, the box controller
   its configuration (``state/<k>/<distance_m>/<tilt_rad>/<pan_rad>``);
2. the expert throws: the tracker sends one sample at release (18 junction numbers,
   joint angles and velocities, release position and velocity:
   :data:`neurocoach.bci.lsl.THROW_CHANNELS`), the marker stream ``release``; a ball
   sensor may send ``outcome/hit`` or ``outcome/miss`` (the truth; the loop needs it
   only during calibration);
3. the windows are cut by sample count around the release: rest ``[r - fixation_s -
   mpe_s, r - mpe_s)``, motor planning and execution ``[r - mpe_s, r)`` (the ERD/ERS
   detector's), and the ErrP detector's input ``[r - fixation_s - mpe_s, r +
   errp_window_s)``, the 800 ms wait included, exactly the offline protocol's windows;
4. the decision is due ``deadline_s`` (650 ms) after the last sample: no ERD/ERS ->
   ``unused``; an ErrP -> ``miss`` (penalty); none -> ``hit`` (reward). The SAPM and the
   throw library learn from it (:func:`neurocoach.experiments.seed000.study.learn_from_trial`),
   the cue ``feedback/hit|miss|none`` plays the seed's audio feedback, and the next
   fixation comes ``iti_s`` later.

The first ``calibration_trials`` usable trials calibrate (the seed's offline sessions,
labelled by the ball sensor): the ERD/ERS and ErrP detectors (our pair,
:func:`neurocoach.eeg.detectors.make_detector_pair`) are cross-validated, fitted and
saved with skops; the action ranges of the quantiser are taken from the calibration
throws. Online trials then visit the box's 36 states in a seeded order.
"""

from __future__ import annotations

import logging
import threading
import time
import warnings
from collections import deque
from typing import Any

import numpy as np

from neurocoach._random import keyed_generator
from neurocoach.bci.feedback import FeedbackDecoder
from neurocoach.bci.live.buffer import WindowRefused
from neurocoach.bci.lsl import THROW_CHANNELS, throw_from_vector
from neurocoach.eeg import detectors as det
from neurocoach.eeg.persistence import load_detector, save_detector
from neurocoach.eeg.simulate import SEED000_CHANNELS
from neurocoach.experiments.live.common import (
    TrialRecord,
    confirm_fit,
    discard_unconfirmed,
    fast_checks,
    fit_in_thread,
    save_fitted,
)
from neurocoach.experiments.seed000.study import learn_from_trial
from neurocoach.learn.automaton import LearningAutomaton
from neurocoach.learn.quantise import ActionQuantiser
from neurocoach.learn.throw_library import ThrowLibrary
from neurocoach.world.ring_throw import N_STATES

__all__ = ["Seed000Live", "state_schedule"]

logger = logging.getLogger(__name__)

_LEAD_S = 0.1  # cues are stamped this far ahead of the stream's now
_RECUE_S = 5.0  # a cue the lab never answers is sent again after this
# ...and never sooner in wall time: a lab played faster than real time does not compute
# faster (its throw takes as long to simulate at x50)
_RECUE_MIN_WALL_S = 1.0
_OUTCOME_WAIT_S = 2.0  # calibration waits this long after the window for the truth
_THROW_WAIT_S = 0.25  # and a trial this long for a tracker sample that has not come
_ERD, _ERRP = "erd_detector", "errp_detector"
_KNOWN = ("fixation", "go", "release", "state", "outcome")
# An online trial's decoder runs once, its answer unused, this long (real time) before the
# window's last sample is due: a decoder idle since the last trial runs cold, 1.55-1.73 ms
# here against 0.50 ms hot, and 0.87 ms a millisecond after such a warm-up
_WARM_UP_LEAD_S = 0.002


def state_schedule(rng_seed: int, n_calibration: int, n_online: int) -> list[int]:
    """The box's state for each trial: calibration at random, online in sessions.

    Online trials visit the 36 states in a seeded order, ``max(1, n_online // 36)``
    throws a state (a session), as seed 000's experts did.
    """
    rng = keyed_generator(rng_seed, 7, 0)
    calibration = rng.integers(N_STATES, size=n_calibration).tolist()
    per_state = max(1, n_online // N_STATES)
    order = keyed_generator(rng_seed, 7, 1).permutation(N_STATES)
    online = [int(s) for s in order for _ in range(per_state)]
    while len(online) < n_online:
        online += online[: n_online - len(online)]
    return [int(s) for s in calibration] + online[:n_online]


class Seed000Live:
    """Seed 000's online trial, for :class:`~neurocoach.experiments.live.session.LiveSession`."""

    needs_robot = False

    def __init__(self, config, rng_seed: int, engine) -> None:
        self.config, self.engine = config, engine
        self.protocol = p = config.protocol
        fs = engine.sfreq_hz
        self.channels = config.pick_channels(SEED000_CHANNELS)
        self.n_rest, self.n_mpe = round(p.fixation_s * fs), round(p.mpe_s * fs)
        self.n_errp = round(p.errp_window_s * fs)
        self.n_total = config.calibration_trials + config.online_trials
        self.schedule = state_schedule(rng_seed, config.calibration_trials + 10_000,
                                       config.online_trials)
        self.n_used_calibration = 0
        self.n_online = 0
        self.decoder: FeedbackDecoder | None = None
        self.quantiser: ActionQuantiser | None = None
        self.automaton: LearningAutomaton | None = None
        self.library = ThrowLibrary()
        self.calibration: dict[str, list] = {"erd": [], "rest": [], "errp": [], "miss": [],
                                             "actions": []}
        self.calibration_metrics: dict[str, Any] | None = None
        self._fitting: threading.Thread | None = None
        self._fitted: dict[str, Any] | None = None
        self.open: dict[str, Any] | None = None  # a trial before its release
        self.ready: deque[dict[str, Any]] = deque()  # released, waiting for the window
        self.box: dict[str, float] | None = None
        self.next_cue: float | None = None  # stream time the next fixation cue is due
        self.cued_at: float | None = None
        self._cued_wall = 0.0  # time.monotonic() of that cue
        self.last_state_cue: int | None = None
        self.tracker: list[tuple[float, np.ndarray]] = []
        self.outcomes: list[tuple[float, str]] = []
        self._warmed_release: float | None = None  # the trial whose decoder was warmed

    # ------------------------------------------------------------------ facts
    @property
    def fitting_thread(self) -> threading.Thread | None:
        """The calibration fit's thread while one runs (it writes the detectors)."""
        return self._fitting

    @property
    def phase(self) -> str:
        if self._fitting is not None:
            return "fitting"
        return "calibration" if self.decoder is None else "online"

    def done(self) -> bool:
        return self.decoder is not None and self.n_online >= self.config.online_trials

    def _trial_state(self) -> int:
        k = self.n_used_calibration if self.decoder is None else \
            self.config.calibration_trials + 10_000 + self.n_online
        return self.schedule[min(k, len(self.schedule) - 1)]

    # ----------------------------------------------------------------- inputs
    def on_stream_event(self, role: str, kind: str) -> None:
        if kind == "lost" and self.open is not None:
            self._exclude_open(f"the {role} stream was lost during the trial")

    def on_eeg(self, samples: np.ndarray, stamps: np.ndarray) -> None:
        pass  # windows are cut from the session's raw buffer

    def on_markers(self, texts: list[str], stamps: np.ndarray) -> None:
        for text, stamp in zip(texts, stamps, strict=True):
            head = text.split("/")[0]
            if head not in _KNOWN:
                self.engine.fault("unknown marker", f"{text!r} at {stamp:.3f}",
                                  "the trial under way is excluded; resynchronising on the "
                                  "next fixation")
                reason = f"unknown marker {text!r}"
                # an exclusion is committed at once: it takes the next trial index
                if self.engine.order_excluded(len(self.engine.records), reason):
                    if self.open is not None:
                        self._exclude_open(reason)
                    elif self.ready:
                        self._exclude_head(reason)
                continue
            if head == "state":
                self.box = self._parse_box(text)
            elif head == "fixation":
                if self.open is not None:
                    self._exclude_open("a new fixation came before this trial's release")
                if self.box is None:
                    self.engine.fault("no box state", "a fixation before any state marker",
                                      "trial excluded")
                self.open = {"fixation": float(stamp), "box": self.box}
                self.cued_at = None
                hit = self.engine.original_reason(len(self.engine.records),
                                                  "unknown marker")
                if hit is not None:  # a replay: the original's unknown marker hit this trial
                    self._exclude_open(hit)
            elif head == "go" and self.open is not None:
                self.open["go"] = float(stamp)
            elif head == "release" and self.open is not None:
                self._released(float(stamp))
            elif head == "outcome":
                self.outcomes.append((float(stamp), text.split("/", 1)[1] if "/" in text
                                      else ""))

    def on_tracker(self, samples: np.ndarray, stamps: np.ndarray) -> None:
        for row, stamp in zip(samples, stamps, strict=True):
            if row.shape[0] != THROW_CHANNELS:
                self.engine.fault("tracker", f"a sample of {row.shape[0]} numbers; expected "
                                  f"{THROW_CHANNELS}", "sample ignored")
                continue
            self.tracker.append((float(stamp), np.asarray(row, float)))
            # streams arrive in their own bursts: a throw stamped before the open trial's
            # fixation is the previous trial's, late through its inlet
            if self.open is not None and stamp >= self.open["fixation"]:
                self._released(float(stamp))

    def _released(self, stamp: float) -> None:
        """The open trial's release (the marker or the tracker's sample, the first)."""
        self.open["release"] = stamp
        self.ready.append(self.open)
        self.open = None

    def _parse_box(self, text: str) -> dict[str, float] | None:
        parts = text.split("/")
        try:
            state = int(parts[1])
            values = [float(v) for v in parts[2:5]]
        except (IndexError, ValueError):
            self.engine.fault("bad state marker", repr(text), "ignored")
            return self.box
        if not 0 <= state < N_STATES or len(values) != 3:
            self.engine.fault("bad state marker", repr(text), "ignored")
            return self.box
        return {"state": state, "distance_m": values[0], "tilt_rad": values[1],
                "pan_rad": values[2]}

    # ------------------------------------------------------------------ loop
    def poll(self, now_local: float) -> None:
        now = self.engine.buffer.last_stamp  # timeouts run on the data's clock
        if now is None:
            return
        if self._fitting is not None:
            self._finish_fit()
            return
        if not self.ready:
            if self.open is None:
                self._maybe_cue(now)
                return
            start = self.open.get("go", self.open["fixation"] + self.protocol.fixation_s)
            why = self.engine.timed_out(len(self.engine.records), now - start,
                                        self.protocol.release_timeout_s)
            if why is not None:
                self._exclude_open(why if why != "timeout" else "no release within "
                                   f"{self.protocol.release_timeout_s:g} s of the go cue")
            return
        trial = self.ready[0]
        buf = self.engine.buffer
        i_r = buf.index_at(trial["release"])
        if i_r is None:
            return
        start = i_r - self.n_mpe - self.n_rest
        try:
            errp_x = buf.window(start, self.n_rest + self.n_mpe + self.n_errp)
            if errp_x is None:
                self._warm_up(trial, start + self.n_rest + self.n_mpe + self.n_errp)
                return
        except WindowRefused as err:
            self._exclude_head(str(err))
            return
        last_index = start + self.n_rest + self.n_mpe + self.n_errp - 1
        throw = self._throw_sample(trial)
        if self.decoder is None:
            self._calibration_trial(trial, errp_x, throw, now)
        else:
            self._online_trial(trial, errp_x, throw, last_index)

    def _warm_up(self, trial: dict[str, Any], stop: int) -> None:
        """Run the decoder on the latest samples, its answer unused, once per online trial
        when the window (samples before ``stop``) is due within :data:`_WARM_UP_LEAD_S`.

        Nothing here decides: a failure or a warning is the real decision's to report.
        """
        if self.decoder is None or self._warmed_release == trial["release"]:
            return
        lead = int(np.ceil(_WARM_UP_LEAD_S * self.engine.clock.speed * self.engine.sfreq_hz))
        if stop - self.engine.buffer.n_received > lead:
            return
        self._warmed_release = trial["release"]
        r, m = self.n_rest, self.n_mpe
        n = r + m + self.n_errp
        x, _ = self.engine.buffer.latest(n)
        if x.shape[1] < n:
            return
        # catch_warnings is process-wide: for this millisecond a warning from another thread
        # is dropped too (the session's threads report through logging, which it leaves alone)
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            try:
                with fast_checks():
                    self.decoder.decode_windows(x[None, :, r:r + m], x[None])
            except Exception:  # noqa: BLE001, S110 (a warm-up: the decision reports its own)
                pass

    def _maybe_cue(self, now: float) -> None:
        if self.done():
            return
        # the re-cue waits on the lab's clock, not the data's: after a stall the data
        # catches up in a burst, and its clock jumps by seconds
        lab_now = self.engine.stream_now()
        if self.cued_at is not None:
            if (self.engine.replaying or lab_now - self.cued_at < _RECUE_S
                    or time.monotonic() - self._cued_wall < _RECUE_MIN_WALL_S):
                return
            self.engine.fault("no fixation", "the lab did not answer the fixation cue",
                              "cued again")
        if self.next_cue is not None and now < self.next_cue:
            return
        state = self._trial_state()
        t = max(now, lab_now) + _LEAD_S  # in the lab's future
        if state != self.last_state_cue:
            self.engine.cue(f"state/{state}", t)
            self.last_state_cue = state
        self.engine.cue("fixation", t)
        self.engine.cue("go", t + self.protocol.fixation_s)
        self.cued_at = lab_now
        self._cued_wall = time.monotonic()

    def _throw_sample(self, trial: dict[str, Any]) -> np.ndarray | None:
        """The tracker's sample of the trial's throw (the last within it), or None."""
        lo, hi = trial["fixation"], trial["release"] + self.protocol.errp_window_s
        self.tracker = [(t, v) for t, v in self.tracker if t >= lo - 10.0]  # bounded
        keep = [v for t, v in self.tracker if lo - 0.5 <= t <= hi]
        return keep[-1] if keep else None

    def _truth(self, trial: dict[str, Any]) -> str | None:
        """The ball sensor's report of the trial, or None (not yet, or never)."""
        lo, hi = trial["fixation"], trial["release"] + self.protocol.errp_window_s + 1.0
        self.outcomes = [(t, o) for t, o in self.outcomes if t >= lo - 10.0]  # bounded
        found = [o for t, o in self.outcomes if lo <= t <= hi]
        return found[-1] if found else None

    def _record(self, trial: dict[str, Any], throw: np.ndarray | None) -> TrialRecord:
        box = trial.get("box") or {}
        phase = "calibration" if self.decoder is None else "online"
        return TrialRecord(len(self.engine.records), phase,
                           extra={"state": box.get("state"),
                                  "fixation_stamp": trial.get("fixation"),
                                  "release_stamp": trial.get("release"), "truth": None,
                                  "pan_rad": box.get("pan_rad")})

    def _done_trial(self, now: float) -> None:
        self.ready.popleft()
        self.next_cue = now + self.protocol.iti_s

    def _exclude_head(self, reason: str) -> None:
        trial = self.ready.popleft()
        record = self._record(trial, None)
        if record.phase == "online":
            self.n_online += 1
        self.engine.exclude(record, reason)
        now = self.engine.buffer.last_stamp
        self.next_cue = None if now is None else now + self.protocol.iti_s

    def _exclude_open(self, reason: str) -> None:
        if self.open is None:
            return
        trial, self.open = self.open, None
        record = self._record(trial, None)
        if record.phase == "online":
            self.n_online += 1
        self.engine.exclude(record, reason)
        now = self.engine.buffer.last_stamp
        self.next_cue = None if now is None else now + self.protocol.iti_s

    # ------------------------------------------------------------ calibration
    def _calibration_trial(self, trial, errp_x, throw, now) -> None:
        truth = self._truth(trial)
        waited = now - trial["release"] - self.protocol.errp_window_s
        if truth is None:
            why = self.engine.timed_out(len(self.engine.records), waited, _OUTCOME_WAIT_S)
            if why is None:
                return  # the ball sensor's report may still come
            self._exclude_head(why if why != "timeout" else
                               "no outcome marker: a calibration trial needs its truth")
            return
        if throw is None and self.engine.timed_out(len(self.engine.records), waited,
                                                   _THROW_WAIT_S) is None:
            return  # the tracker's sample may come a moment after the EEG
        if throw is None or trial.get("box") is None:
            self._exclude_head("no throw sample from the tracker" if throw is None
                               else "no box state before the trial")
            return
        record = self._record(trial, throw)
        record.extra["truth"] = truth
        windows = {"errp": errp_x.astype(np.float32), "throw": throw}
        self.engine.finish(record, None, windows)
        self._add_calibration(errp_x, truth == "miss", throw)
        self._done_trial(now)
        if self.n_used_calibration >= self.config.calibration_trials and self._fitting is None:
            self._fit()

    def _add_calibration(self, errp_x: np.ndarray, miss: bool, throw: np.ndarray) -> None:
        r, m = self.n_rest, self.n_mpe
        self.calibration["rest"].append(errp_x[:, :r])
        self.calibration["erd"].append(errp_x[:, r:r + m])
        self.calibration["errp"].append(errp_x)
        self.calibration["miss"].append(bool(miss))
        self.calibration["actions"].append(throw[:18])
        self.n_used_calibration += 1

    def _fit(self, wait: bool = False) -> None:
        """Fit the detectors in a thread (the loop keeps the streams read meanwhile)."""
        c = self.calibration
        y = np.array(c["miss"], int)
        if min(np.bincount(y, minlength=2)) < 5:
            self.engine.fault("calibration", f"{int(y.sum())} misses and "
                              f"{int(len(y) - y.sum())} hits: 5-fold CV needs 5 of each",
                              "calibrating on more trials")
            return  # the next usable trial extends the calibration and fits again
        X_erd = np.concatenate([np.stack(c["erd"]), np.stack(c["rest"])])
        y_erd = np.r_[np.ones(len(c["erd"]), int), np.zeros(len(c["rest"]), int)]
        X_errp = np.stack(c["errp"])
        actions = np.stack(c["actions"])
        rng = keyed_generator(self.engine.rng_seed, 8, 0)
        paths = {name: self.engine.save_detector_path(name) for name in (_ERD, _ERRP)}
        discard_unconfirmed(paths.values())  # a fit before this one failed, or a run stopped
        fs = self.engine.sfreq_hz

        def work() -> dict[str, Any]:
            erd, errp = det.make_detector_pair("paper" if self.config.decoder == "seed"
                                               else "ours")
            metrics = {}
            for name, pipe, X, yy in (("erd", erd, X_erd, y_erd), ("errp", errp, X_errp, y)):
                scores = det.cross_validate_detector(pipe, X, yy, 5, rng=rng)
                metrics[name] = {k: v for k, v in scores.items() if k != "y_pred"}
            erd.fit(X_erd, y_erd)
            errp.fit(X_errp, y)
            def save() -> None:  # here, not on the loop's thread: a save takes 0.1-0.3 s
                for name, pipe, task in ((_ERD, erd, "erd"), (_ERRP, errp, "errp")):
                    save_detector(paths[name], pipe, channels=self.channels, sfreq_hz=fs,
                                  task=task)

            return {"erd": erd, "errp": errp, "metrics": metrics, "n": len(y),
                    "quantiser": ActionQuantiser.from_samples(actions, 2),
                    "unsaved": save_fitted(save)}

        self._fitted = None
        self._fitting = fit_in_thread(work, lambda result: setattr(self, "_fitted", result))
        if wait:
            self._fitting.join()
            self._finish_fit()

    def _finish_fit(self) -> None:
        if self._fitting.is_alive():
            return
        self._fitting, fitted = None, self._fitted
        if fitted is None or "error" in fitted:
            self.engine.fault("calibration", "fitting the detectors failed "
                              f"({'no result' if fitted is None else fitted['error']})",
                              "calibrating on more trials")
            return
        self.quantiser, self.calibration_metrics = fitted["quantiser"], fitted["metrics"]
        confirm_fit(self.engine, fitted, "seed000_calibration",
                    {"quantiser_low": self.quantiser.low, "quantiser_high": self.quantiser.high,
                     "bins_per_dim": np.array(self.quantiser.bins_per_dim)},
                    "the detectors", "them")
        self._start_online(FeedbackDecoder(fitted["erd"], fitted["errp"]))
        logger.info("calibrated on %d trials: ERD/ERS %.2f, ErrP %.2f (5-fold)", fitted["n"],
                    self.calibration_metrics["erd"]["accuracy"],
                    self.calibration_metrics["errp"]["accuracy"])

    def _start_online(self, decoder: FeedbackDecoder) -> None:
        self.decoder = decoder
        self.automaton = LearningAutomaton(N_STATES, self.quantiser.n_actions,
                                           rule="normalised")

    # ----------------------------------------------------------------- online
    def _online_trial(self, trial, errp_x, throw, last_index) -> None:
        now = self.engine.buffer.last_stamp
        record = self._record(trial, throw)
        record.extra["truth"] = self._truth(trial)
        waited = now - trial["release"] - self.protocol.errp_window_s
        if throw is None and self.engine.timed_out(record.trial, waited,
                                                   _THROW_WAIT_S) is None:
            return  # the tracker's sample may come a moment after the EEG
        if throw is None or trial.get("box") is None:
            self._exclude_head("no throw sample from the tracker" if throw is None
                               else "no box state before the trial")
            return
        action_vector, measured = throw_from_vector(throw)
        action = int(self.quantiser.index(action_vector[None])[0])
        r, m = self.n_rest, self.n_mpe
        try:
            with fast_checks():
                feedback = self.decoder.decode_windows(errp_x[None, :, r:r + m],
                                                       errp_x[None])[0]
        except Exception as err:  # noqa: BLE001 (the trial abstains; the loop goes on)
            self.engine.fault("decoder error", f"{type(err).__name__}: {err}",
                              "the trial abstains")
            self.ready.popleft()
            self.n_online += 1
            self.engine.exclude(record, f"decoder error: {type(err).__name__}")
            self.next_cue = now + self.protocol.iti_s
            return
        decision = "unused" if feedback.reward is None else (
            "hit" if feedback.reward > 0 else "miss")
        params = {"q": measured.q.tolist(), "qdot": measured.qdot.tolist(),
                  "release_position_m": measured.release_position_m.tolist(),
                  "release_velocity_mps": measured.release_velocity_mps.tolist(),
                  "pan_rad": float(trial["box"]["pan_rad"])}
        record.decision, record.reward = decision, feedback.reward
        record.extra.update(action=action, erd_detected=feedback.erd_detected,
                            errp_probability=feedback.errp_probability, params=params)
        self.ready.popleft()
        self.n_online += 1
        if self.engine.finish(record, last_index):
            learn_from_trial(self.automaton, self.library, int(trial["box"]["state"]), action,
                             feedback.reward, params)
            self.engine.cue(f"feedback/{'none' if decision == 'unused' else decision}")
        self.next_cue = now + self.protocol.iti_s

    # ----------------------------------------------------------------- resume
    def restore(self, stored: list[tuple[dict, dict | None]]) -> None:
        """Rebuild the learner from the stored trials (the store is the truth)."""
        for record, windows in stored:
            if record["phase"] == "calibration" and not record["excluded"] and windows:
                self._add_calibration(windows["errp"].astype(float),
                                      record.get("truth") == "miss", windows["throw"])
        saved = self.engine.store.load_checkpoint(self.engine.run_id, "seed000_calibration")
        erd_path, errp_path = (self.engine.save_detector_path(n) for n in (_ERD, _ERRP))
        if saved is not None and erd_path.exists() and errp_path.exists():
            _, arrays = saved
            self.quantiser = ActionQuantiser(arrays["quantiser_low"], arrays["quantiser_high"],
                                             int(arrays["bins_per_dim"]))
            fs = self.engine.sfreq_hz
            erd, _ = load_detector(erd_path, channels=self.channels, sfreq_hz=fs)
            errp, _ = load_detector(errp_path, channels=self.channels, sfreq_hz=fs)
            self._start_online(FeedbackDecoder(erd, errp))
        elif self.n_used_calibration >= self.config.calibration_trials:
            # the loop reads on while it fits, unless decided trials wait for the learner
            self._fit(wait=any(r["phase"] == "online" for r, _ in stored))
        for record, _ in stored:
            if record["phase"] != "online":
                continue
            self.n_online += 1
            if not record["excluded"] and record.get("params") is not None:
                learn_from_trial(self.automaton, self.library, int(record["state"]),
                                 int(record["action"]), record["reward"], record["params"])

    # ---------------------------------------------------------------- summary
    def learner_summary(self) -> dict[str, Any]:
        """The SAPM per state: best action's probability, updates (for the heat map)."""
        if self.automaton is None:
            return {"kind": "sapm", "calibrated": False,
                    "calibration_trials": self.n_used_calibration}
        a = self.automaton
        best = [a.best(s) for s in range(N_STATES)]
        return {"kind": "sapm", "calibrated": True, "n_states": N_STATES,
                "best_action": best,
                "best_probability": [a.probability(s, b) for s, b in enumerate(best)],
                "n_updates": [a.n_updates(s) for s in range(N_STATES)],
                "states": {"distances": 4, "tilts": 3, "pans": 3}}

    def summary(self, records: list[TrialRecord]) -> dict[str, Any]:
        """What the session measured: calibration CV, decoded against true outcomes."""
        online = [r for r in records if r.phase == "online" and not r.excluded]
        with_truth = [r for r in online if r.extra.get("truth") in ("hit", "miss")
                      and r.decision in ("hit", "miss")]
        agree = [r.decision == r.extra["truth"] for r in with_truth]
        return {"calibration": self.calibration_metrics,
                "calibration_trials_used": self.n_used_calibration,
                "online_decided": len(online),
                "online_unused": sum(r.decision == "unused" for r in online),
                "decoded_equals_truth": float(np.mean(agree)) if agree else None,
                "n_with_truth": len(with_truth)}

    def make_robot(self):  # pragma: no cover (seed 000's loop moves no robot)
        raise NotImplementedError
