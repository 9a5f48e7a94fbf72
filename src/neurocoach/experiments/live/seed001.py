"""Seed 001 online: the robot reaches a basket, the observer's ErrP says how wrong it was.

The trial (seed 001, sections II.A and III.B), on the LSL clock:

1. the loop commands the robot to a basket (through its safety gate,
   :class:`~neurocoach.robot.safety.SafeRobot`; the command also goes out on
   ``neurocoach-robot`` with the trial's index); the participant's screen shows the
   move and stamps ``move/<basket>/<trial>`` (0-4 from the left) on the lab's marker
   stream at its onset (``move/<basket>`` alone is taken for the pending command);
2. the EEG is preprocessed causally as it streams, the filters keeping their state
   across chunks (:class:`~neurocoach.bci.live.filters.StreamingFilter`): a mains notch
   and its first harmonic, a 0.5-10 Hz Butterworth band-pass of order 4 (the seed's
   band), the common average; after a gap or NaN samples the filters restart and the
   next 3 s are not decided on;
3. the epoch ``[onset + epoch_tmin_s, onset + epoch_tmax_s)`` (-0.2-0.8 s) goes to the
   decoder: the seed's features (bipolar derivations, samples 0.15-0.7 s at 64 Hz,
   :func:`neurocoach.experiments.seed001.simulation.make_seed001_decoder`) with the
   seed's AdaBoost over functional trees (``decoder: seed``) or our shrinkage LDA
   (``decoder: ours``, the default: a decision in under a millisecond against about
   40 ms), which decodes one of five classes, Left-2 .. Right-2, the error relative to the
   basket the observer judges against; the decision is due ``deadline_s`` after the
   epoch's last sample;
4. the learner (the seed's Q-learning, or our adaptive target learner: the lab config's
   ``learner``) takes the decoded class's reward (-1, -0.5, +1) and picks the next
   basket.

Calibration first: ``calibration_trials`` moves to baskets in a balanced random order
while the observer judges against the centre basket (the seed's first experiment), so
a move's label is its basket; the decoder is cross-validated (5-fold), fitted and saved
with skops, and its confusion is what the adaptive learner knows of it.

The learners of :mod:`neurocoach.learn.basket_learners` and
:mod:`neurocoach.learn.basket_adaptive` run as they do offline, one run, in a thread
of their own: their ``decode(actions, rng)`` call hands the next basket to the loop and
waits for the decoded class, so the live learner is the offline one, step for step.
"""

from __future__ import annotations

import logging
import queue
import threading
from typing import Any

import numpy as np
from sklearn.model_selection import StratifiedKFold, cross_val_predict

from neurocoach._random import keyed_generator
from neurocoach.bci import readout
from neurocoach.bci.feedback import through_steps
from neurocoach.bci.live.buffer import SampleBuffer, WindowRefused
from neurocoach.bci.live.filters import StreamingFilter, butter_bandpass_sos, notch_sos
from neurocoach.eeg.persistence import load_detector, save_detector
from neurocoach.eeg.simulate_seed001 import SEED001_CHANNELS
from neurocoach.experiments.live.common import (
    TrialRecord,
    confirm_fit,
    discard_unconfirmed,
    fast_checks,
    fit_in_thread,
    save_fitted,
)
from neurocoach.experiments.seed001.simulation import make_seed001_decoder
from neurocoach.learn.basket_adaptive import AdaptiveConfig, run_target_adaptive
from neurocoach.learn.basket_learners import (
    CLASS_NAMES,
    CLASS_REWARDS,
    N_BASKETS,
    QLearningConfig,
    run_q_learning,
)
from neurocoach.robot.basket_arm import BasketArm

__all__ = ["LEARNERS", "Seed001Live"]

logger = logging.getLogger(__name__)

#: The online learners a lab may choose (the lab config's ``learner``).
LEARNERS = ("q_learning", "target_adaptive")
#: The decoders a lab may choose (the lab config's ``decoder``) -> their classifier on
#: the seed's features: ``seed``, AdaBoost over functional trees (about 40 ms a
#: decision here), ``ours``, shrinkage LDA (under 1 ms).
DECODERS = {"seed": "adaboost_ft", "ours": "lda_shrinkage"}
_DECODER = "seed001_decoder"
_SETTLE_S = 3.0  # after a filter restart, no window before this
_CENTRE = 2


class _Stop(Exception):
    """Ends a learner's thread when the session ends first."""


class LearnerThread:
    """An offline basket learner driven one step at a time by the live loop.

    Parameters
    ----------
    kind : {"q_learning", "target_adaptive"}
    budget : int
        Steps before the learner ends uncommitted.
    calibration : ndarray, shape (5, 5)
        The decoder's calibration confusion (the adaptive learner's knowledge).
    rng : numpy.random.Generator
    """

    def __init__(self, kind: str, budget: int, calibration: np.ndarray,
                 rng: np.random.Generator) -> None:
        self._requests: queue.Queue = queue.Queue()
        self._replies: queue.Queue = queue.Queue()
        self.outcome = None
        self.kind = kind
        if kind == "q_learning":
            def target():
                return run_q_learning(self._decode, 1, QLearningConfig(budget=budget), rng)
        else:
            def target():
                return run_target_adaptive(self._decode, 1, calibration,
                                           AdaptiveConfig(budget=budget), rng)
        self._thread = threading.Thread(target=self._run, args=(target,), daemon=True,
                                        name="basket-learner")
        self._thread.start()

    def _run(self, target) -> None:
        try:
            self.outcome = target()
            self._requests.put(("done", None))
        except _Stop:
            pass
        except Exception as err:  # noqa: BLE001 (reported to the loop, which goes on)
            self._requests.put(("error", err))

    def _decode(self, actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        self._requests.put(("act", int(actions[0])))
        reply = self._replies.get()
        if reply is None:
            raise _Stop
        return np.array([reply])

    def next_action(self, timeout_s: float = 5.0) -> int | None:
        """The basket the learner wants next; None once it has committed or run out."""
        kind, value = self._requests.get(timeout=timeout_s)
        if kind == "error":
            raise value
        return None if kind == "done" else value

    def tell(self, decoded_class: int) -> None:
        """The class decoded for the basket last asked."""
        self._replies.put(int(decoded_class))

    def close(self) -> None:
        """End the learner's thread."""
        self._replies.put(None)


class Seed001Live:
    """Seed 001's online trial, for :class:`~neurocoach.experiments.live.session.LiveSession`."""

    needs_robot = True

    def __init__(self, config, rng_seed: int, engine, learner: str = "q_learning",
                 decoder: str = "ours") -> None:
        self.config, self.engine = config, engine
        self.protocol = p = config.protocol
        self.learner_kind = learner
        self.decoder_kind = decoder
        fs = engine.sfreq_hz
        self.channels = config.pick_channels(SEED001_CHANNELS)
        n_ch = len(self.channels)
        sos = [butter_bandpass_sos(0.5, 10.0, fs, order=4)]
        sos += [notch_sos(f, fs) for f in (config.line_freq_hz, 2 * config.line_freq_hz)
                if f < fs / 2 - 1]
        self.filter = StreamingFilter(np.concatenate(sos), n_ch)
        self.filtered = SampleBuffer(n_ch, 1.0 / fs, engine.buffer_s)
        self.settle_until = int(round(_SETTLE_S * fs))
        self.n_epoch = int(round((p.epoch_tmax_s - p.epoch_tmin_s) * fs))
        order = keyed_generator(rng_seed, 9, 1).permutation(
            np.tile(np.arange(N_BASKETS), -(-config.calibration_trials // N_BASKETS)))
        self.calibration_order = [int(b) for b in order]
        self.rng_seed = rng_seed
        self.calibration_windows: list[np.ndarray] = []
        self.calibration_labels: list[int] = []
        self.confusion: np.ndarray | None = None
        self._fitting: threading.Thread | None = None
        self._fitted: dict[str, Any] | None = None
        self.decoder = None
        self.learner: LearnerThread | None = None
        self.learner_done = False
        self.pending: dict[str, Any] | None = None  # the commanded move
        self.early: list[tuple[int, int, float]] = []  # onsets ahead of their command
        # a command that timed out may still be on its way through the lab: the next one
        # waits for its move (or for another timeout), or the lab stays a trial behind
        self.overdue: tuple[int, float] | None = None  # (trial, data stamp to give up)
        self._held_since: float | None = None  # data stamp since which no move could start
        self._held_told = False  # the operator was told of this hold
        self.onsets: list[tuple[float, int]] = []
        self.wanted: int | None = None  # the learner's request not yet decided
        self.n_online = 0
        self.moves: list[tuple[int, float]] = []  # (basket, reward) of decided moves
        self.chosen: int | None = None
        self._robot_refused = False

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
        return self.decoder is not None and (
            self.learner_done or self.n_online >= self.config.online_trials)

    def make_robot(self) -> BasketArm:
        """The simulated five-basket arm."""
        return BasketArm()

    # ----------------------------------------------------------------- inputs
    def on_stream_event(self, role: str, kind: str) -> None:
        if kind == "lost" and self.pending is not None and role == "eeg":
            self._exclude_pending(f"the {role} stream was lost during the trial")

    def on_eeg(self, samples: np.ndarray, stamps: np.ndarray) -> None:
        """Filter and re-reference a chunk, restarting the filters at each gap or bad sample.

        The restart happens at the sample where the gap or the bad sample is, not at the
        chunk's end: the output (and the settling that follows) is the same whatever
        the chunk sizes the inlet delivered, which is what lets a replay decide alike.
        """
        buf = self.filtered
        first = buf.n_received  # running index of this chunk's first sample
        bad = ~np.isfinite(samples).all(axis=1)
        gap = np.zeros(len(stamps), bool)
        if buf.last_stamp is not None:
            gap[0] = stamps[0] - buf.last_stamp > 1.5 * buf.interval_s
        gap[1:] = np.diff(stamps) > 1.5 * buf.interval_s
        # segments: a restart at each gap and after each bad sample; a bad one alone
        edges = np.flatnonzero(gap | bad | np.r_[False, bad[:-1]])
        bounds = np.unique(np.r_[0, edges, len(stamps)])
        settle = int(round(_SETTLE_S / buf.interval_s))
        y = np.empty(samples.shape, np.float64)
        for a, b in zip(bounds[:-1], bounds[1:], strict=True):
            if bad[a]:
                y[a:b] = np.nan
                self.filter.reset()  # the filter's state is not the signal's any more
                self.settle_until = first + b + settle
                continue
            if gap[a]:
                self.filter.reset()
                self.settle_until = first + a + settle
            y[a:b] = self.filter.process(samples[a:b].T).T
        y = y - y.mean(axis=1, keepdims=True)  # common average reference (NaN stays NaN)
        buf.extend(y, stamps)

    def on_markers(self, texts: list[str], stamps: np.ndarray) -> None:
        for text, stamp in zip(texts, stamps, strict=True):
            head, _, rest = text.partition("/")
            if head == "move":
                fields = rest.split("/")
                try:
                    basket = int(fields[0])
                    trial = int(fields[1]) if len(fields) > 1 else None
                except ValueError:
                    basket, trial = -1, None
                if not 0 <= basket < N_BASKETS:
                    self.engine.fault("bad move marker", repr(text), "ignored")
                    continue
                self._onset(basket, trial, float(stamp))
            elif head == "chosen":
                try:
                    self.chosen = int(rest)
                except ValueError:
                    self.engine.fault("bad chosen marker", repr(text), "ignored")
            elif head in ("rest", "countdown"):
                continue
            else:
                self.engine.fault("unknown marker", f"{text!r} at {stamp:.3f}",
                                  "the pending trial is excluded; resynchronising on the "
                                  "next move")
                reason = f"unknown marker {text!r}"
                if self.pending is not None and self.engine.order_excluded(
                        self.pending["trial"], reason):
                    self._exclude_pending(reason)

    def on_tracker(self, samples, stamps) -> None:  # pragma: no cover (no tracker)
        pass

    def _onset(self, basket: int, trial: int | None, stamp: float) -> None:
        pending = self.pending
        if self.overdue is not None and trial == self.overdue[0]:
            self.overdue = None
            self.engine.fault("late move", f"move/{basket} (trial {trial}) after its "
                              "trial timed out", "ignored; the next command goes out now")
            return
        if pending is not None and "onset" not in pending and trial in (None, pending["trial"]):
            if basket != pending["basket"]:
                self.engine.fault("wrong move", f"the robot reached basket {basket}; it was "
                                  f"commanded to {pending['basket']}", "trial excluded")
                self._exclude_pending(f"the robot reached basket {basket}, not "
                                      f"{pending['basket']}")
                return
            pending["onset"] = stamp
            return
        if trial is not None and trial >= len(self.engine.records) and (
                pending is None or trial > pending["trial"]):
            # a move ahead of this session's command: a replay of the original's, taken
            # once it is what this session would command
            self.early.append((basket, trial, stamp))
            return
        self.engine.fault("unexpected move", f"move/{basket} (trial {trial}) with no such "
                          "command pending", "ignored")

    def _hold_for_settling(self, now: float) -> None:
        """No move while the filters settle; when EEG keeps them from settling (a channel
        NaN for good, gaps closer than the settling time), the operator is told, once for
        each such stretch: the session waits for usable EEG, it decides nothing on it."""
        if self._held_since is None:
            self._held_since, self._held_told = now, False
            return
        held_s = now - self._held_since
        if not self._held_told and held_s > _SETTLE_S + self.protocol.move_timeout_s:
            self._held_told = True
            self.engine.fault("eeg unusable", f"the filters have not settled for {held_s:.1f} s "
                              "(NaN samples or gaps in the EEG)",
                              "no move is commanded until they settle")

    # ------------------------------------------------------------------ loop
    def poll(self, now_local: float) -> None:
        now = self.engine.buffer.last_stamp  # timeouts run on the data's clock
        if now is None:
            return
        if self._fitting is not None:
            self._finish_fit()
            return
        if self.pending is None:
            if self.overdue is not None and now < self.overdue[1]:
                return  # the lab may still be showing the move that timed out
            self.overdue = None
            lead = round(-self.protocol.epoch_tmin_s / self.filtered.interval_s)
            if self.filtered.n_received - lead < self.settle_until:
                self._hold_for_settling(now)  # the filters settle (at the start, after a
                return  # gap or a bad sample) before a move
            self._held_since = None
            self._command(now)
            return
        pending = self.pending
        if "onset" not in pending:
            why = self.engine.timed_out(pending["trial"], now - pending["commanded"],
                                        self.protocol.move_timeout_s)
            if why is not None:
                self._exclude_pending(why if why != "timeout" else "no move marker within "
                                      f"{self.protocol.move_timeout_s:g} s of the command")
                self.overdue = (pending["trial"], now + self.protocol.move_timeout_s)
            return
        buf = self.filtered
        start = buf.index_at(pending["onset"] + self.protocol.epoch_tmin_s)
        if start is None:
            return
        if start < self.settle_until:
            self._exclude_pending("the filters were settling after a gap in the EEG")
            return
        try:
            epoch = buf.window(start, self.n_epoch)
            raw_ok = self.engine.buffer.window(start, self.n_epoch)  # gaps and NaN
        except WindowRefused as err:
            self._exclude_pending(str(err))
            return
        if epoch is None or raw_ok is None:
            return
        last_index = start + self.n_epoch - 1
        if self.decoder is None:
            self._calibration_trial(pending, epoch)
        else:
            self._online_trial(pending, epoch, last_index)

    def _command(self, now: float) -> None:
        if self.done():
            return
        basket = self._planned()
        if basket is None:
            return
        trial = len(self.engine.records)
        self.early = [e for e in self.early if e[1] >= trial]
        hit = self.engine.original_reason(trial, ("unknown marker", "no move marker"))
        if hit is not None:  # a replay: the original excluded this trial for its timing
            self._pend(basket, trial, now)
            self._exclude_pending(hit)
            return
        if self.early and self.early[0][1] == trial:
            # the move this session would command, already shown (a replay's): taken as
            # the answer to it, a wrong basket included
            seen, _, onset = self.early.pop(0)
            self._pend(basket, trial, onset)
            self._onset(seen, trial, onset)
            return
        if not self.engine.move_robot(basket, trial, self.phase):
            return
        self._pend(basket, trial, now)

    def _pend(self, basket: int, trial: int, commanded: float) -> None:
        """The trial under way: a move to ``basket`` commanded at data time ``commanded``."""
        self.pending = {"basket": basket, "commanded": commanded, "trial": trial,
                        "phase": self.phase}

    def _planned(self) -> int | None:
        """The basket of the next move (None: the learner has finished or is thinking)."""
        if self.decoder is None:
            return self.calibration_order[len(self.calibration_labels)
                                          % len(self.calibration_order)]
        if self.wanted is None:
            try:
                self.wanted = self.learner.next_action()
            except queue.Empty:
                self.engine.fault("learner", "no next basket within 5 s", "waiting")
                return None
            if self.wanted is None:
                self.learner_done = True
                return None
        return self.wanted

    def _record(self, pending: dict[str, Any]) -> TrialRecord:
        return TrialRecord(len(self.engine.records), pending["phase"],
                           extra={"action": pending["basket"],
                                  "onset_stamp": pending.get("onset")})

    def _exclude_pending(self, reason: str) -> None:
        if self.pending is None:
            return
        pending, self.pending = self.pending, None
        record = self._record(pending)
        if record.phase == "online":
            self.n_online += 1
        self.engine.exclude(record, reason)

    # ------------------------------------------------------------ calibration
    def _calibration_trial(self, pending, epoch) -> None:
        record = self._record(pending)
        record.extra["label"] = CLASS_NAMES[pending["basket"]]
        self.pending = None
        self.engine.finish(record, None, {"epoch": epoch.astype(np.float32)})
        self._add_calibration(epoch, pending["basket"])
        if len(self.calibration_labels) >= self.config.calibration_trials \
                and self._fitting is None:
            self._fit()

    def _add_calibration(self, epoch: np.ndarray, basket: int) -> None:
        self.calibration_windows.append(epoch)
        self.calibration_labels.append(int(basket))  # judged against the centre

    def _fit(self, wait: bool = False) -> None:
        """Cross-validate and fit the decoder in a thread (the loop reads on meanwhile)."""
        X = np.stack(self.calibration_windows)
        y = np.asarray(self.calibration_labels)
        n_splits = int(min(5, np.bincount(y, minlength=N_BASKETS).min()))
        fs = self.engine.sfreq_hz
        seed_fit = int(keyed_generator(self.rng_seed, 9, 2).integers(2**31))
        seed_cv = int(keyed_generator(self.rng_seed, 9, 3).integers(2**31))
        path = self.engine.save_detector_path(_DECODER)
        discard_unconfirmed([path])  # a fit before this one failed, or a run stopped

        def work() -> dict[str, Any]:
            decoder = make_seed001_decoder(list(self.channels), fs,
                                           self.protocol.epoch_tmin_s, random_state=seed_fit,
                                           classifier=DECODERS[self.decoder_kind])
            if n_splits >= 2:
                cv = StratifiedKFold(n_splits, shuffle=True, random_state=seed_cv)
                predicted = cross_val_predict(decoder, X, y, cv=cv)
                counts = np.zeros((N_BASKETS, N_BASKETS))
                np.add.at(counts, (y, predicted), 1.0)
                confusion = (counts + 0.5) / (counts + 0.5).sum(axis=1, keepdims=True)
            else:
                confusion = np.full((N_BASKETS, N_BASKETS), 1.0 / N_BASKETS)
            decoder.fit(X, y)
            # written here, not on the loop's thread: a save takes 0.1-0.3 s
            unsaved = save_fitted(lambda: save_detector(
                path, decoder, channels=list(self.channels), sfreq_hz=fs, task="errp5",
                classes=list(CLASS_NAMES)))
            return {"decoder": decoder, "confusion": confusion, "n": len(y),
                    "unsaved": unsaved}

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
            self.engine.fault("calibration", "fitting the decoder failed "
                              f"({'no result' if fitted is None else fitted['error']})",
                              "calibrating on more trials")
            return
        confirm_fit(self.engine, fitted, "seed001_calibration",
                    {"confusion": fitted["confusion"]}, "the decoder", "it")
        self._start_online(fitted["decoder"], fitted["confusion"])

    def _start_online(self, decoder, confusion: np.ndarray) -> None:
        self.decoder, self.confusion = decoder, confusion
        self.learner = LearnerThread(self.learner_kind, self.config.online_trials, confusion,
                                     keyed_generator(self.rng_seed, 9, 0))

    # ----------------------------------------------------------------- online
    def _online_trial(self, pending, epoch, last_index) -> None:
        record = self._record(pending)
        self.pending = None
        try:
            with fast_checks():
                final, features = through_steps(self.decoder, epoch[None])
                decoded = int(readout.predict(final, features)[0])
        except Exception as err:  # noqa: BLE001 (the trial abstains; the loop goes on)
            self.engine.fault("decoder error", f"{type(err).__name__}: {err}",
                              "the trial abstains")
            self.n_online += 1
            self.engine.exclude(record, f"decoder error: {type(err).__name__}")
            return
        reward = float(CLASS_REWARDS[decoded])
        record.decision, record.reward = CLASS_NAMES[decoded], reward
        record.extra["decoded_class"] = decoded
        self.n_online += 1
        if self.engine.finish(record, last_index):
            self.wanted = None
            self.moves.append((pending["basket"], reward))
            self.learner.tell(decoded)
        # an excluded trial leaves the learner's request open: the move is made again

    # ----------------------------------------------------------------- resume
    def restore(self, stored: list[tuple[dict, dict | None]]) -> None:
        """Rebuild the decoder and replay the decided moves into a new learner."""
        for record, windows in stored:
            if record["phase"] == "calibration" and not record["excluded"] and windows:
                self._add_calibration(windows["epoch"].astype(float), int(record["action"]))
        saved = self.engine.store.load_checkpoint(self.engine.run_id, "seed001_calibration")
        path = self.engine.save_detector_path(_DECODER)
        if saved is not None and path.exists():
            decoder, _ = load_detector(path, channels=list(self.channels),
                                       sfreq_hz=self.engine.sfreq_hz)
            self._start_online(decoder, saved[1]["confusion"])
        elif len(self.calibration_labels) >= self.config.calibration_trials:
            # the loop reads on while it fits, unless decided moves wait for the learner
            self._fit(wait=any(r["phase"] == "online" for r, _ in stored))
        for record, _ in stored:
            if record["phase"] != "online":
                continue
            self.n_online += 1
            if record["excluded"]:
                continue
            wanted = self.learner.next_action()
            if wanted != record["action"]:
                self.engine.fault("resume", f"the learner asked for basket {wanted}; the "
                                  f"store holds {record['action']}", "continuing")
            self.learner.tell(int(record["decoded_class"]))
            self.moves.append((int(record["action"]), float(record["reward"])))

    # ---------------------------------------------------------------- summary
    def learner_summary(self) -> dict[str, Any]:
        """Per basket: moves, mean reward and (Q-learning) the Q-values, for the page."""
        summary: dict[str, Any] = {"kind": self.learner_kind, "calibrated": self.decoder
                                   is not None, "n_baskets": N_BASKETS}
        counts = np.zeros(N_BASKETS, int)
        total = np.zeros(N_BASKETS)
        q = np.zeros(N_BASKETS)
        alpha = QLearningConfig().alpha
        for basket, reward in self.moves:
            counts[basket] += 1
            total[basket] += reward
            q[basket] += alpha * (reward - q[basket])  # the seed's update, gamma 0
        summary.update(moves=counts.tolist(),
                       mean_reward=[total[b] / counts[b] if counts[b] else None
                                    for b in range(N_BASKETS)])
        if self.learner_kind == "q_learning":
            summary["q_values"] = q.tolist()
        if self.learner is not None and self.learner.outcome is not None:
            committed = int(self.learner.outcome.committed_basket[0])
            summary["committed_basket"] = None if committed < 0 else committed
        if self.confusion is not None:
            summary["calibration_confusion"] = np.round(self.confusion, 4).tolist()
        return summary

    def summary(self, records: list[TrialRecord]) -> dict[str, Any]:
        """The learner's result beside the observer's chosen basket (when the lab says)."""
        learner = self.learner_summary()
        committed = learner.get("committed_basket")
        if self.learner is not None:
            self.learner.close()
        return {"learner": self.learner_kind, "committed_basket": committed,
                "chosen_basket": self.chosen,
                "found": None if committed is None or self.chosen is None
                else committed == self.chosen,
                "online_decided": sum(1 for r in records if r.phase == "online"
                                      and not r.excluded)}
