"""Run a live session in this process against a (faulty) virtual lab in another one."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from neurocoach.bci.live.config import MIN_CALIBRATION, LabConfig, StreamSpec, virtual_lab_streams
from neurocoach.bci.live.streams import PinnedInlet
from neurocoach.experiments.live.session import LiveSession

LAB_SCRIPT = Path(os.environ.get("NC_LAB_SCRIPT", Path(__file__).with_name("live_lab.py")))


def start_lab(paradigm: str, prefix: str, suffix: str, *, speed: float = 20.0,
              faults: dict | None = None, impostor: bool = False, report: Path | None = None,
              trials: int | None = None) -> subprocess.Popen:
    """The lab in a process of its own, once it says it is ready."""
    args = [sys.executable, str(LAB_SCRIPT), paradigm, "--prefix", prefix, f"--suffix={suffix}",
            "--speed", str(speed), "--faults", json.dumps(faults or {})]
    if impostor:
        args.append("--impostor")
    if report is not None:
        args += ["--report", str(report)]
    if trials is not None:
        args += ["--trials", str(trials)]
    lab = subprocess.Popen(args, stdout=subprocess.PIPE, text=True)
    line = lab.stdout.readline()
    assert line.startswith("lab ready"), line
    return lab


def lab_config(paradigm: str, prefix: str, *, calibration: int | None = None, online: int = 4,
               **kwargs) -> LabConfig:
    return LabConfig(paradigm, calibration_trials=calibration or MIN_CALIBRATION[paradigm],
                     online_trials=online, streams=virtual_lab_streams(paradigm, prefix),
                     stream_timeout_s=20.0, **kwargs)


class DecisionListener:
    """Everything published on a session's decision stream, until its completion."""

    def __init__(self, suffix: str) -> None:
        name = f"neurocoach-decisions{suffix}"
        self.inlet = PinnedInlet("decisions", StreamSpec(name, "Markers", name))
        self.messages: list[dict] = []
        self.complete = threading.Event()
        self.inlet.connect_in_background()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.complete.wait(0.01):
            texts, _ = self.inlet.pull()
            for text in texts:
                self.messages.append(json.loads(text))
                if self.messages[-1].get("event") == "complete":
                    self.complete.set()

    def close(self) -> None:
        self.complete.wait(5.0)
        self.complete.set()
        self.thread.join(timeout=2.0)
        self.inlet.close()


@dataclass
class LiveRun:
    run_dir: Path
    result: dict[str, Any]
    report: dict[str, Any]
    suffix: str
    decisions: list[dict]


def run_live(run_dir: Path, paradigm: str, *, faults: dict | None = None,
             impostor: bool = False, speed: float = 20.0, calibration: int | None = None,
             online: int = 4, session_kwargs: dict | None = None, **config_kwargs) -> LiveRun:
    """A whole session against a lab of its own (stream names no other test uses)."""
    tag = uuid.uuid4().hex[:8]
    prefix, suffix = f"nctest-{tag}", f"-{tag}"
    report = run_dir.parent / f"{run_dir.name}-lab.json"
    lab = start_lab(paradigm, prefix, suffix, speed=speed, faults=faults, impostor=impostor,
                    report=report)
    listener = DecisionListener(suffix)
    try:
        run_dir.mkdir(parents=True)
        cfg = lab_config(paradigm, prefix, calibration=calibration, online=online,
                         **config_kwargs)
        session = LiveSession(run_dir, cfg, 0, output_suffix=suffix, **(session_kwargs or {}))
        result = session.run()
        lab.wait(timeout=30)
    finally:
        listener.close()
        if lab.poll() is None:
            lab.kill()
            lab.wait()
    return LiveRun(run_dir, result, json.loads(report.read_text()), suffix,
                   listener.messages)
