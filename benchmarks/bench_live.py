"""Decision latency of the live loop (issue 21), beside the floor it stands on.

    .venv/bin/python benchmarks/bench_live.py [--trials 5000] [--speed 50]
        [--paradigms seed000 seed001]

1. LSL transport alone: an outlet and an inlet on loopback in this process, 32
   channels at 256 Hz in 8-sample chunks; latency from the LSL time stamp of a chunk's
   last sample to the moment ``pull_chunk`` returns it (p50 / p99 / max).
2. The ErrP decision alone: our fitted seed-001 decoder (shrinkage LDA over bin means)
   on one 32-channel epoch, and seed 000's ErrP detector on one 7-channel window.
3. The whole loop: ``neurocoach live virtual-lab`` in another process at ``--speed``
   times real time, a :class:`~neurocoach.experiments.live.session.LiveSession` here;
   per paradigm, the decision latency (the window's last sample's time stamp to the
   push of the decision, in real seconds) over the online trials, and the share of
   deadlines met. The ratio to the transport's p50 says how close the loop is to its
   floor. Seed 001's learner ends when it commits to a basket, so its session has as
   many online trials as the learner needs, at most ``--trials``.

The loop's own part (``processing_ms``: from the moment the window's last sample was
pulled to the push) is printed beside it: the lab here pushes a millisecond of wall
time's samples at once (``--chunk``: 10 at 200 Hz and x50, one at real time), so a
window's last sample can wait up to a millisecond for its push, the lab's wait, not the
loop's. The figure of a
real-time run: ``--speed 1 --trials 170 --paradigms seed000`` (about 10 minutes).
Latencies are measured on the local LSL clock; the machine's load moves them (run
nothing else meanwhile). Nothing here is a test.

4. The soak, in the same run: the stream time the sessions played, the samples
   received against those the lab stamped over that span (the lab drops none, so any
   difference is lost), the gaps and NaN samples the buffer saw, the faults reported,
   and this process's resident memory sampled every 5 s, with its least-squares trend
   per hour of stream time. Seed 000's 6,200 trials at x50 are about 8 h of stream
   (7.83 h in 577 s here).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _percentiles(values_ms: list[float]) -> str:
    v = np.asarray(values_ms, float)
    if v.size == 0:
        return "no samples"
    return (f"p50 {np.percentile(v, 50):.2f} ms, p99 {np.percentile(v, 99):.2f} ms, "
            f"max {v.max():.2f} ms (n={v.size})")


def transport(n_chunks: int = 4000) -> float:
    """Push to pull on loopback; returns the p50 in ms."""
    from mne_lsl.lsl import StreamInfo, StreamInlet, StreamOutlet, local_clock, resolve_streams

    name = f"bench-transport-{time.time_ns()}"
    outlet = StreamOutlet(StreamInfo(name, "EEG", 32, 256.0, "float32", name))
    info = [s for s in resolve_streams(timeout=5.0) if s.source_id == name][0]
    inlet = StreamInlet(info, processing_flags=("clocksync",))
    inlet.open_stream(timeout=5.0)
    inlet.time_correction(timeout=5.0)
    chunk = np.zeros((8, 32), np.float32)
    latencies = []
    for _ in range(n_chunks):
        stamp = local_clock()
        outlet.push_chunk(chunk, timestamp=stamp)
        while True:
            data, stamps = inlet.pull_chunk(timeout=0.0)
            if len(stamps):
                latencies.append(1e3 * (local_clock() - float(stamps[-1])))
                break
        time.sleep(0.0005)
    inlet.close_stream()
    del outlet
    print(f"LSL transport alone (32 ch, 256 Hz, 8-sample chunks): {_percentiles(latencies)}")
    return float(np.percentile(latencies, 50))


def decision_alone(n_calls: int = 2000) -> None:
    from neurocoach.eeg import detectors as det
    from neurocoach.eeg.simulate import simulate_trials

    rng = np.random.default_rng(0)
    errp = rng.random(300) < 0.58
    trials = simulate_trials(np.ones(300, bool), errp, rng)
    X, y = det.errp_epochs(trials, errp)
    pipe = det.make_errp_detector_ours().fit(X, y)
    times = []
    for k in range(n_calls):
        t = time.perf_counter()
        pipe.predict(X[k % X.shape[0]][None])
        times.append(1e3 * (time.perf_counter() - t))
    print(f"ErrP decision alone (seed 000's window, our detector): {_percentiles(times)}")


class _Memory:
    """This process's resident memory, sampled every ``every_s`` seconds in a thread."""

    def __init__(self, every_s: float = 5.0) -> None:
        import threading

        import psutil

        self._process = psutil.Process()
        self.samples: list[tuple[float, float]] = []  # (wall s, RSS MB)
        self._stop = threading.Event()
        self._every_s = every_s
        self._start = time.perf_counter()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(self._every_s):
            self.samples.append((time.perf_counter() - self._start,
                                 self._process.memory_info().rss / 2**20))

    def stop(self) -> list[tuple[float, float]]:
        self._stop.set()
        self._thread.join()
        return self.samples


def one_session(paradigm: str, trials: int, speed: float, seed: int) -> tuple[dict, dict]:
    """One virtual-lab session, run in this process; its ``live.json`` and its stream's
    accounting, with this process's memory sampled meanwhile."""
    from neurocoach.bci.live.config import LabConfig
    from neurocoach.experiments.live.session import LiveSession

    sfreq_hz = 200.0 if paradigm == "seed000" else 256.0
    chunk = min(1024, max(1, round(speed * sfreq_hz / 1000.0)))  # a millisecond a push
    lab = subprocess.Popen([sys.executable, "-m", "neurocoach", "live", "virtual-lab",
                            "--paradigm", paradigm, "--trials", str(trials), "--speed",
                            str(speed), "--seed", str(seed), "--chunk", str(chunk)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        with tempfile.TemporaryDirectory() as tmp:
            run_dir = Path(tmp) / "run"
            run_dir.mkdir()
            config = LabConfig(paradigm, online_trials=trials, stream_timeout_s=30.0)
            session = LiveSession(run_dir, config, seed, record=False)
            memory = _Memory()
            start = time.perf_counter()
            result = session.run()
            wall = time.perf_counter() - start
            buf = session.buffer
            # the lab stamps its samples on the stream's own clock, at the nominal rate:
            # the samples that span should hold, against those received
            span_s = (buf.last_stamp - buf.first_stamp) if buf.n_received else 0.0
            expected = int(round(span_s / buf.interval_s)) + 1 if buf.n_received else 0
            stream = {"wall_s": wall, "stream_s": span_s, "received": buf.n_received,
                      "expected": expected, "gaps": buf.n_gaps, "bad": buf.n_bad,
                      "rss": memory.stop()}
    finally:
        try:
            lab.wait(timeout=30)  # it ends on the session's "complete"
        except subprocess.TimeoutExpired:  # a lab that fell behind
            lab.kill()
            lab.wait()
    return result, stream


def _in_child(function, *args):
    """``function(*args)`` in a fresh process: no session's streams outlive it to meet
    the next session's lab."""
    from concurrent.futures import ProcessPoolExecutor
    from multiprocessing import get_context

    with ProcessPoolExecutor(max_workers=1, mp_context=get_context("spawn")) as pool:
        return pool.submit(function, *args).result()


def whole_loop(paradigm: str, trials: int, speed: float, floor_ms: float) -> None:
    """Sessions one after another (seeds 0, 1, ..., each in a fresh process) until
    ``trials`` online trials were decided: seed 000's is one session; seed 001's ends
    when its learner commits."""
    lat, own, met, excluded, sessions, faults = [], [], [], 0, 0, 0
    streams = []
    start = time.perf_counter()
    while len(lat) < trials:
        before = len(lat)
        result, stream = _in_child(one_session, paradigm, trials - len(lat), speed, sessions)
        sessions += 1
        streams.append(stream)
        faults += len(result["faults"])
        online = [t for t in result["trials"] if t["phase"] == "online" and not t["excluded"]]
        lat += [t["latency_ms"] for t in online if t["latency_ms"] is not None]
        own += [t["processing_ms"] for t in online if t.get("processing_ms") is not None]
        met += [bool(t["deadline_met"]) for t in online]
        excluded += sum(t["excluded"] for t in result["trials"] if t["phase"] == "online")
        if len(lat) == before:
            break  # a session that decided nothing would loop for ever
    wall = time.perf_counter() - start
    p50 = np.percentile(lat, 50) if lat else float("nan")
    print(f"{paradigm} loop at x{speed:g}, {len(lat)} decided online trials ({excluded} "
          f"excluded) in {sessions} session(s), {wall:.0f} s: {_percentiles(lat)}; deadlines "
          f"met {np.mean(met) if met else float('nan'):.4f}; p50 / transport p50 = "
          f"{p50 / floor_ms:.1f}")
    print(f"  of which the loop's own part (the window's last sample pulled to the "
          f"decision pushed): {_percentiles(own)}")
    stream_h = sum(s["stream_s"] for s in streams) / 3600
    lost = sum(max(0, s["expected"] - s["received"]) for s in streams)
    print(f"  stream: {stream_h:.2f} h of stream time, {sum(s['received'] for s in streams)} "
          f"samples received of {sum(s['expected'] for s in streams)} stamped, {lost} lost, "
          f"{sum(s['gaps'] for s in streams)} gaps, {sum(s['bad'] for s in streams)} NaN; "
          f"{faults} faults reported")
    longest = max(streams, key=lambda s: s["stream_s"])
    rss = longest["rss"]
    if len(rss) >= 3:
        t_h = np.array([w for w, _ in rss]) * speed / 3600  # stream hours, as the lab plays
        mb = np.array([m for _, m in rss])
        half = t_h >= t_h[-1] / 2
        slope = np.polyfit(t_h, mb, 1)[0]
        late = np.polyfit(t_h[half], mb[half], 1)[0] if half.sum() >= 3 else float("nan")
        print(f"  memory of the longest session's process ({longest['stream_s'] / 3600:.2f} h "
              f"of stream; RSS every 5 s): {mb[0]:.0f} MB at the first sample, "
              f"{mb.max():.0f} MB max, {mb[-1]:.0f} MB at the end; trend {slope:+.2f} MB per "
              f"stream hour over all {len(mb)} samples, {late:+.2f} over the second half")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=5000)
    parser.add_argument("--speed", type=float, default=50.0)
    parser.add_argument("--paradigms", nargs="+", default=["seed000", "seed001"])
    args = parser.parse_args()
    floor = transport()
    decision_alone()
    for paradigm in args.paradigms:
        whole_loop(paradigm, args.trials, args.speed, floor)


if __name__ == "__main__":
    main()
