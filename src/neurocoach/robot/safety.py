"""The robot behind one interface, moving only while the loop is alive.

:class:`RobotArm` is what a robot must do for the live loop: start a motion towards a
target, advance it by one control tick, halt. The MuJoCo Jaco implements it today
(:class:`~neurocoach.robot.jaco_motion.JacoArm`), seed 001's five-basket arm too
(:class:`~neurocoach.robot.basket_arm.BasketArm`); a Kinova driver would implement the
same three methods.

:class:`SafeRobot` runs the arm's control ticks in its own thread and lets it move only
while the loop's heartbeat (:meth:`SafeRobot.beat`) is at most ``heartbeat_timeout_s``
old (200 ms by default). A stale heartbeat, or :meth:`SafeRobot.stop` (a key, an LSL
marker, the operator page's button: all call it), halts the arm within one tick (10 ms
by default), well inside the 100 ms the lab's safety asks. Every halt is recorded with
its reason and its delay. Written by hand: no maintained library wraps a robot in such
a watchdog.
"""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

from neurocoach._validate import check_float

__all__ = ["Halt", "RobotArm", "SafeRobot"]

logger = logging.getLogger(__name__)


@runtime_checkable
class RobotArm(Protocol):
    """What the live loop needs of a robot (any thread may call ``halt``)."""

    def start_motion(self, target: Any) -> None:
        """Begin moving towards ``target`` (the robot's own kind of goal)."""

    def step(self, dt_s: float) -> bool:
        """Advance the motion by ``dt_s`` seconds; True while still moving."""

    def halt(self) -> None:
        """Stop at once, where the arm is."""


@dataclass(frozen=True)
class Halt:
    """One halt: why, when (monotonic s), and how long after its cause the arm stopped."""

    reason: str
    time_s: float
    delay_s: float


class SafeRobot:
    """A robot that moves only while the loop's heartbeat is fresh.

    Parameters
    ----------
    arm : RobotArm
    heartbeat_timeout_s : float
        The oldest heartbeat the arm may move on (0.2 s).
    tick_s : float
        Control period of the motion thread (0.01 s).
    """

    def __init__(self, arm: RobotArm, heartbeat_timeout_s: float = 0.2,
                 tick_s: float = 0.01) -> None:
        if not isinstance(arm, RobotArm):
            raise TypeError(f"arm must implement RobotArm; got {type(arm).__name__}.")
        self.arm = arm
        self.heartbeat_timeout_s = check_float("heartbeat_timeout_s", heartbeat_timeout_s,
                                               min_value=0.01, max_value=5.0)
        self.tick_s = check_float("tick_s", tick_s, min_value=0.001, max_value=0.05)
        self.halts: list[Halt] = []
        self._beat = time.monotonic()
        self._moving = False
        self._stopped = False
        self._lock = threading.Lock()
        self._quit = threading.Event()
        self._thread = threading.Thread(target=self._run, name="robot", daemon=True)
        self._thread.start()

    @property
    def moving(self) -> bool:
        """A motion is under way."""
        return self._moving

    @property
    def stopped(self) -> bool:
        """:meth:`stop` was called: no motion starts until :meth:`release`."""
        return self._stopped

    def beat(self) -> None:
        """The loop is alive (call it every loop iteration)."""
        self._beat = time.monotonic()

    def heartbeat_age_s(self) -> float:
        """Seconds since the last :meth:`beat`."""
        return time.monotonic() - self._beat

    def move(self, target: Any) -> bool:
        """Start a motion; False (and nothing moves) when stopped or the heartbeat is stale."""
        with self._lock:
            if self._stopped or self.heartbeat_age_s() > self.heartbeat_timeout_s:
                return False
            self.arm.start_motion(target)
            self._moving = True
        return True

    def stop(self, reason: str = "stop") -> None:
        """Halt now and refuse new motions (the loop's safety path)."""
        t = time.monotonic()
        with self._lock:
            self._stopped = True
            was_moving = self._moving
            self.arm.halt()
            self._moving = False
        if was_moving:
            self.halts.append(Halt(reason, time.monotonic(), time.monotonic() - t))
            logger.warning("robot halted: %s", reason)

    def release(self) -> None:
        """Allow motions again after :meth:`stop` (the operator's resume)."""
        with self._lock:
            self._stopped = False

    def close(self) -> None:
        """Halt and end the motion thread."""
        self.stop("session ended")
        self._quit.set()
        self._thread.join(timeout=1.0)

    def _run(self) -> None:
        next_tick = time.monotonic()
        while not self._quit.is_set():
            next_tick += self.tick_s
            with self._lock:
                if self._moving:
                    age = self.heartbeat_age_s()
                    if age > self.heartbeat_timeout_s:
                        self.arm.halt()
                        self._moving = False
                        self.halts.append(Halt("heartbeat lost", time.monotonic(),
                                               age - self.heartbeat_timeout_s))
                        logger.warning("robot halted: heartbeat %.0f ms old", 1e3 * age)
                    else:
                        self._moving = bool(self.arm.step(self.tick_s))
            time.sleep(max(0.0, next_tick - time.monotonic()))
