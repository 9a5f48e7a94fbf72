"""The live session's screens: the operator page and the participant's screen.

:class:`~neurocoach.ui.server.UIServer` serves them from ``neurocoach live run`` on
127.0.0.1 (FastAPI under uvicorn; plain HTML, CSS and JavaScript from the package).
"""

__all__ = ["server"]
