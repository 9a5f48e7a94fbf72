"""The operator page and the participant's screen of a live session, served on 127.0.0.1.

:class:`UIServer` runs a FastAPI application under uvicorn in a thread of its own, beside
:class:`~neurocoach.experiments.live.session.LiveSession`'s loop. It only reads what the
loop hands it (the status snapshot the session's status thread prepares, and the
screen's event log) and writes through three doors: pause, resume and stop (stop halts
the robot through the session's safety path, :meth:`LiveSession.stop`). If the server
fails, or every browser closes, the loop runs on unchanged.

Routes
------
``GET /``
    The operator page: traces and channel quality, the trial timeline, decision latency
    against the deadline, the learner, faults; pause, resume, stop.
``GET /participant``
    The participant's screen: seed 000's fixation cross, go cue and audio feedback;
    seed 001's five baskets and the robot's move.
``GET /api/status``
    JSON: ``paradigm``, ``phase``, ``trial``, ``n_trials``, ``last_decision``,
    ``latency_ms`` (``last``, ``p50``, ``p99``, ``deadline``, ``recent``), ``channels``
    (``name``, ``flags``, ``rms_uv``, ``rate_hz``, ``nominal_hz``), ``faults``,
    ``learner``, ``paused``, ``stopped``, ``robot``, ``trials`` (the timeline).
``GET /api/traces``
    The last 2 s of every channel, decimated, in µV.
``GET /api/scene``
    Seed 001's scene (``Baskets-v0``): the baskets' centres and radius, the arm's start.
``GET /api/screen?after=K``
    The screen events after id ``K`` (cues, feedback, robot moves), each with
    ``due_in_ms``: when the protocol wants it drawn, from now.
``POST /api/drawn``
    The screen reports a cue drawn; the session stamps it on ``neurocoach-screen``.
``POST /api/pause``, ``/api/resume``, ``/api/stop``
    The operator's controls.

The page is plain HTML, CSS and JavaScript in ``neurocoach/ui/static`` (no build step,
no asset from the internet): a canvas for the traces, the heat map and the scene.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from importlib import resources
from typing import Any

from pydantic import BaseModel, Field

__all__ = ["UIServer", "make_app"]

logger = logging.getLogger(__name__)

_STATIC = resources.files("neurocoach.ui") / "static"


class Drawn(BaseModel):
    """What the participant's screen reports of a cue it drew."""

    id: int = Field(ge=0)
    text: str = Field(max_length=200)
    delay_ms: float = Field(ge=0.0, le=60_000.0)  # from the frame to the report


def _page(name: str) -> str:
    return (_STATIC / name).read_text(encoding="utf-8")


def make_app(server: UIServer):
    """The FastAPI application that views ``server.session`` (a :class:`LiveSession`).

    Parameters
    ----------
    server : UIServer
        Its ``session`` (set once the session exists; until then the API answers 503)
        has ``status()``, ``traces()``, ``screen_events(after)``, ``screen_drawn(id,
        text, delay_s)``, ``pause_event`` and ``stop(reason)``.
    """
    from fastapi import FastAPI, HTTPException, Query
    from fastapi.responses import HTMLResponse, JSONResponse, Response
    from fastapi.staticfiles import StaticFiles

    from neurocoach.store.run_dir import finite_json

    def live() -> Any:
        if server.session is None:
            raise HTTPException(503, "the session is starting")
        return server.session

    app = FastAPI(title="neurocoach live", docs_url=None, redoc_url=None,
                  openapi_url=None)
    app.mount("/static", StaticFiles(directory=str(_STATIC)), name="static")

    @app.get("/", response_class=HTMLResponse)
    def operator() -> str:
        return _page("operator.html")

    @app.get("/favicon.ico")
    def favicon() -> Response:
        return Response(status_code=204)

    @app.get("/participant", response_class=HTMLResponse)
    def participant() -> str:
        return _page("participant.html")

    @app.get("/api/status")
    def status() -> JSONResponse:
        return JSONResponse(finite_json(live().status()))

    @app.get("/api/traces")
    def traces() -> JSONResponse:
        return JSONResponse(finite_json(live().traces()))

    @app.get("/api/screen")
    def screen(after: int = Query(-1, ge=-1)) -> JSONResponse:
        return JSONResponse(finite_json(live().screen_events(after)))

    @app.get("/api/scene")
    def scene() -> dict[str, Any]:
        from neurocoach.world import baskets

        return {"baskets_xy_m": baskets.BASKET_XY_M.tolist(),
                "start_extension_m": baskets.START_EXTENSION_M,
                "basket_radius_m": baskets.BASKET_RADIUS_M}

    @app.post("/api/drawn")
    def drawn(report: Drawn) -> dict[str, Any]:
        stamp = live().screen_drawn(report.id, report.text, report.delay_ms / 1e3)
        return {"stamp_s": stamp}

    @app.post("/api/pause")
    def pause() -> dict[str, Any]:
        live().pause_event.set()
        return {"paused": True}

    @app.post("/api/resume")
    def resume() -> dict[str, Any]:
        live().pause_event.clear()
        return {"paused": False}

    @app.post("/api/stop")
    def stop() -> dict[str, Any]:
        live().stop("operator page")
        return {"stopped": True}

    return app


def free_port(host: str = "127.0.0.1") -> int:
    """A port nothing listens on now (the OS's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((host, 0))
        return int(s.getsockname()[1])


class UIServer:
    """Serve a session's pages on ``127.0.0.1:port`` from a daemon thread.

    Parameters
    ----------
    session : LiveSession, optional
        The session to view; may be set later (the pages wait for it).
    port : int, optional
        0 (default): a free port, chosen at :meth:`start`.
    host : str
        Loopback only by default: the page has controls and no login.
    """

    def __init__(self, session: Any = None, port: int = 0, host: str = "127.0.0.1") -> None:
        #: The session viewed (may be set after :meth:`start`).
        self.session = session
        self.host = host
        self.port = int(port)
        self._server = None
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        """The operator page's address."""
        return f"http://{self.host}:{self.port}/"

    def start(self, timeout_s: float = 10.0) -> str:
        """Start serving; returns :attr:`url` once the server accepts connections."""
        import uvicorn

        from neurocoach._validate import InputError

        if self.port == 0:
            self.port = free_port(self.host)
        config = uvicorn.Config(make_app(self), host=self.host, port=self.port,
                                log_level="warning", access_log=False, lifespan="off",
                                ws="none")
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(target=self._serve, name="ui-server", daemon=True)
        self._thread.start()
        end = time.monotonic() + timeout_s
        while not self._server.started:
            if not self._thread.is_alive():
                raise InputError(f"--ui-port {self.port}: the operator page could not be "
                                 "served (is the port in use?); give another port, or "
                                 "--no-ui.")
            if time.monotonic() > end:
                raise InputError(f"--ui-port {self.port}: the operator page did not start "
                                 f"within {timeout_s:g} s; give another port, or --no-ui.")
            time.sleep(0.02)
        logger.info("operator page at %s", self.url)
        return self.url

    def _serve(self) -> None:
        try:
            self._server.run()
        except BaseException as err:  # noqa: BLE001 (the view dies; the loop must not)
            logger.warning("the operator page stopped: %s", err)

    def stop(self, timeout_s: float = 5.0) -> None:
        """Stop serving (the session runs on)."""
        if self._server is not None:
            self._server.should_exit = True
        if self._thread is not None:
            self._thread.join(timeout=timeout_s)
