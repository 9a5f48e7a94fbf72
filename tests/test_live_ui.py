"""The operator page and the participant's screen, in a real browser (issue 22).

Debian's chromium, headless, driven through chromedriver by Selenium, loads the pages of
a live session against a virtual lab (its own process). The tests read what the page
shows and compare it with ``/api/status``; they close the browser and kill the page's
server mid-session and compare the session's decisions with a run without a page.
Skipped where chromium or chromedriver is not installed; ``.ci/run`` installs both and
sets ``NEUROCOACH_REQUIRE_BROWSER``, which turns the skip into a failure.
"""

from __future__ import annotations

import json
import os
import shutil
import threading
import time
import urllib.request
import uuid

import numpy as np
import pytest

from live_helpers import DecisionListener, lab_config, start_lab
from neurocoach.bci.live.recording import load_recording
from neurocoach.experiments.live.replay import replay_session
from neurocoach.experiments.live.session import LiveSession
from neurocoach.ui.server import UIServer

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
if os.environ.get("NEUROCOACH_REQUIRE_BROWSER") and not (CHROMIUM and DRIVER):
    raise RuntimeError("NEUROCOACH_REQUIRE_BROWSER is set but chromium or chromedriver is "
                       "missing: apt-get install chromium chromium-driver")
needs_browser = pytest.mark.skipif(not (CHROMIUM and DRIVER),
                                   reason="Debian's chromium and chromium-driver are needed")
SPEED = 4.0
ONLINE = 16  # enough that the session outlives the browser steps on a loaded machine


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=5) as answer:
        return json.loads(answer.read())


def _browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                "--disable-gpu", "--window-size=1280,900", "--autoplay-policy="
                "no-user-gesture-required", "--disable-background-timer-throttling",
                "--disable-renderer-backgrounding", "--disable-backgrounding-occluded-windows"):
        options.add_argument(arg)
    # the browser yields the CPU to the session (2 cores here: its loop, the lab, chromium)
    service = Service(DRIVER, popen_kw={"preexec_fn": lambda: os.nice(15)})
    return webdriver.Chrome(service=service, options=options)


def _wait(predicate, timeout_s: float, what: str):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out waiting for {what}")


def _not_blank(png: bytes) -> float:
    """The spread of a screenshot's pixel values (0 for a blank page)."""
    import io

    from PIL import Image

    pixels = np.asarray(Image.open(io.BytesIO(png)).convert("L"), float)
    return float(pixels.std())


class Watched:
    """A seed-001 session run with its pages served, watched by a browser, and then
    left by it: the browser quits, then the server is killed, the session runs on."""

    def __init__(self, root, paradigm: str, speed: float = SPEED) -> None:
        tag = uuid.uuid4().hex[:8]
        self.prefix, self.suffix = f"nctest-{tag}", f"-{tag}"
        self.run_dir = root / "run"
        self.run_dir.mkdir()
        self.lab = start_lab(paradigm, self.prefix, self.suffix, speed=speed)
        self.listener = DecisionListener(self.suffix)
        self.ui = UIServer()  # first, as `live run` does: the pages wait for the session
        self.url = self.ui.start()
        self.result: dict | None = None
        self.created = threading.Event()
        self.thread = threading.Thread(target=self._run, args=(paradigm,), daemon=True)
        self.thread.start()
        assert self.created.wait(30)

    def _run(self, paradigm: str) -> None:
        cfg = lab_config(paradigm, self.prefix, online=ONLINE)
        # made in the thread that runs it (its store's SQLite connection is this thread's)
        self.session = LiveSession(self.run_dir, cfg, 0, output_suffix=self.suffix)
        self.session.detailed_status = True
        self.ui.session = self.session
        self.created.set()
        self.result = self.session.run()

    def decided(self) -> int:
        return sum(1 for r in self.session.records if r.phase == "online" and not r.excluded)

    def finish(self) -> None:
        self.thread.join(timeout=180)
        self.lab.wait(timeout=30)
        self.listener.close()


@pytest.fixture(scope="module")
def watched(tmp_path_factory):
    """Seed 001: the operator page and the participant's screen open while it runs."""
    run = Watched(tmp_path_factory.mktemp("ui"), "seed001")
    seen: dict = {}
    driver = _browser()
    try:
        driver.get(run.url + "participant")
        participant = driver.current_window_handle
        driver.switch_to.new_window("window")  # both drawn at once, neither in the back
        driver.get(run.url)
        _wait(lambda: run.decided() >= 3, 150, "three decided trials")
        canvas = driver.find_element("id", "traces")
        seen["times"] = [canvas.get_attribute("data-stream-time")]
        seen["pixels"] = [driver.execute_script("return arguments[0].toDataURL()", canvas)]
        time.sleep(0.6)
        seen["times"].append(canvas.get_attribute("data-stream-time"))
        seen["pixels"].append(driver.execute_script("return arguments[0].toDataURL()",
                                                    canvas))
        # one read of what one status drew (the page redraws its tables 4 times a second)
        seen["rows"], seen["latency_shown"] = driver.execute_script(
            "return [[...document.querySelectorAll('#timeline tbody tr')].map("
            "r => [...r.cells].map(c => c.textContent)),"
            " document.getElementById('lat-last').textContent]")
        seen["status"] = _get(run.url + "api/status")
        started = time.perf_counter()
        for _ in range(20):
            _get(run.url + "api/status")
        seen["status_ms"] = 1e3 * (time.perf_counter() - started) / 20
        seen["operator_png"] = driver.get_screenshot_as_png()
        driver.switch_to.window(participant)
        seen["drawn"] = _wait(lambda: driver.execute_script(
            "return window.neurocoachDrawn.length >= 2 && window.neurocoachDrawn"), 30,
            "two moves drawn on the participant's screen")
        seen["participant_png"] = driver.get_screenshot_as_png()
    finally:
        driver.quit()  # every browser closes: the loop runs on
    seen["trial_at_close"] = len(run.session.records)
    time.sleep(1.0)
    run.ui.stop()  # and the page's server dies
    seen["server_alive"] = run.ui._thread.is_alive()
    run.finish()
    return run, seen


@needs_browser
def test_the_operator_page_shows_the_session_as_the_api_does(watched, tmp_path):
    run, seen = watched
    assert seen["times"][0] != seen["times"][1], "the traces' stream time did not move"
    assert seen["pixels"][0] != seen["pixels"][1], "the traces were not redrawn"
    by_trial = {t["trial"]: t for t in seen["status"]["trials"]}
    decided = [row for row in seen["rows"] if row[4] != "-"]
    assert len(decided) >= 3, seen["rows"]
    for index, _, decision, _, latency, _ in decided:
        api = by_trial[int(index)]
        assert decision == api["decision"]
        assert latency == f"{api['latency_ms']:.2f}"
    assert seen["latency_shown"] == decided[0][4]  # the newest decision's latency
    status = seen["status"]
    for key in ("paradigm", "phase", "trial", "n_trials", "last_decision", "latency_ms",
                "channels", "faults", "learner"):
        assert key in status, key
    assert {"last", "p50", "p99"} <= set(status["latency_ms"])
    assert [c["name"] for c in status["channels"]] == run.session.channel_names
    assert all(isinstance(c["flags"], list) for c in status["channels"])
    for name in ("operator_png", "participant_png"):
        (tmp_path / f"{name}.png").write_bytes(seen[name])
        assert _not_blank(seen[name]) > 5.0, name


@needs_browser
def test_status_answers_within_50_ms_during_a_32_channel_session(watched):
    run, seen = watched
    assert len(run.session.channel_names) == 32
    assert seen["status_ms"] < 50.0, seen["status_ms"]


@needs_browser
def test_each_drawn_move_is_stamped_on_the_screen_stream(watched):
    """The recording holds the screen's stamps: each drawn move shortly after its
    command (loopback, a headless frame), in the order drawn."""
    run, seen = watched
    streams = {s["info"]["name"][0]: s for s in load_recording(run.run_dir / "recording.xdf")}

    def markers(name):
        s = streams[name]
        return [(float(t), json.loads(v[0])) for v, t in zip(s["time_series"],
                                                              s["time_stamps"], strict=True)]

    moves = [(t, m) for t, m in markers(f"neurocoach-robot{run.suffix}") if "move" in m]
    drawn = markers(f"neurocoach-screen{run.suffix}")
    assert len(drawn) >= 2
    for stamp, d in drawn:
        commanded = [t for t, m in moves if str(m["move"]) == d["drawn"] and t <= stamp]
        assert commanded, d
        assert 0.0 <= stamp - commanded[-1] < 0.25, (stamp - commanded[-1], d)


@needs_browser
def test_closing_the_browser_and_killing_the_server_change_no_decision(watched, tmp_path):
    """The session runs on after its browser quits and its server dies, to its end, and a
    session without a page (the replay: the same loop, no UI, over the same recorded
    streams) decides every trial as it did; the decision stream and the recording hold
    those decisions.

    Two live runs of the virtual lab are not compared with each other: the lab draws each
    trial's background EEG where the command finds its stream, so the wall-clock timing
    of two runs gives a near-threshold epoch other noise (seen here: one trial of 32
    decided otherwise in two of four such pairs, with a page or without)."""
    run, seen = watched
    assert not seen["server_alive"]
    assert seen["trial_at_close"] < len(run.session.records), "the session ended first"
    assert run.result and not run.result.get("stopped")
    out = tmp_path / "replay"
    out.mkdir()
    plain = replay_session(run.run_dir, out, speed=20.0)
    ours = [(t["trial"], t["decision"], t["excluded"]) for t in run.result["trials"]]
    theirs = [(t["trial"], t["decision"], t["excluded"]) for t in plain["trials"]]
    assert ours == theirs and plain["same_decisions"] is True
    published = [m for m in run.listener.messages if "trial" in m]
    assert [m["decision"] for m in published] == [t[1] for t in ours]

    def recorded(run_dir, name):  # the decision stream as the recording holds it
        streams = {s["info"]["name"][0]: s for s in load_recording(run_dir / "recording.xdf")}
        rows = [json.loads(v[0]) for v in streams[name]["time_series"]]
        return [(r["trial"], r["decision"], r["excluded"]) for r in rows if "trial" in r]

    assert recorded(run.run_dir, f"neurocoach-decisions{run.suffix}") == ours


@needs_browser
def test_seed000_s_cues_are_drawn_stamped_and_stop_ends_the_session(tmp_path):
    """The participant's screen draws the fixation cross, the go cue and the feedback
    (with its tone) at the protocol's times; the operator's Stop ends the session."""
    run = Watched(tmp_path, "seed000", speed=20.0)
    driver = _browser()
    try:
        driver.get(run.url + "participant")
        driver.find_element("id", "start").click()  # the gesture that allows sound
        participant = driver.current_window_handle
        drawn = _wait(lambda: driver.execute_script(
            "const d = window.neurocoachDrawn;"
            "return d.some(e => e.text.startsWith('feedback/')) && d"), 120,
            "an online trial's feedback on the participant's screen")
        tones = driver.execute_script("return window.neurocoachTones")
        png = driver.get_screenshot_as_png()
        driver.switch_to.new_window("window")
        driver.get(run.url)
        _wait(lambda: driver.find_element("id", "paradigm").text == "seed000", 10,
              "the operator page")
        driver.find_element("id", "stop").click()
        driver.switch_to.alert.accept()
        run.thread.join(timeout=30)
        stopped = _get(run.url + "api/status")["stopped"]
        driver.switch_to.window(participant)
    finally:
        driver.quit()
        run.ui.stop()
        run.lab.wait(timeout=30)
        run.listener.close()
    assert run.result == {"stopped": True, "trials": len(run.session.records)}
    assert stopped
    texts = [d["text"] for d in drawn]
    assert {"fixation", "go"} <= set(texts) and not any(t.startswith("state/") for t in texts)
    feedback = [t for t in texts if t.startswith("feedback/")]
    expected = {"feedback/hit": [880], "feedback/miss": [220], "feedback/none": []}
    assert tones[: len(expected[feedback[0]])] == expected[feedback[0]]
    assert _not_blank(png) > 1.0
    streams = {s["info"]["name"][0]: s for s in load_recording(run.run_dir / "recording.xdf")}
    cues = streams[f"neurocoach-cues{run.suffix}"]
    assert cues["time_series"][-1] == ["complete"]  # the recording holds the end
    # every cue is stamped on the EEG stream's clock (fixation and go ahead, the rest when
    # pushed): its due time on the local clock
    due = [(v[0], run.session.clock.to_local(t))
           for v, t in zip(cues["time_series"], cues["time_stamps"], strict=True)]
    screen = streams[f"neurocoach-screen{run.suffix}"]
    delays = []
    for v, t in zip(screen["time_series"], screen["time_stamps"], strict=True):
        text = json.loads(v[0])["drawn"]
        # its cue: the last one due before it was drawn, within the 50 ms early that the
        # page's clock alignment is allowed below
        before = [d for c, d in due if c == text and d <= t + 0.05]
        assert before, (text, t, due)
        delays.append(t - before[-1])
    # those drawn before the operator's window opened (a new window's start-up on two
    # busy cores may hold a frame back)
    alone = np.array(delays[: len(drawn) - 1])
    assert alone.size >= 3, alone
    # drawn on time: the page aligns to the session's clock by half its poll's round trip
    assert np.all((alone >= -0.05) & (alone < 0.25)), np.round(alone, 3)
    assert np.median(np.abs(alone)) < 0.05, np.round(alone, 3)
