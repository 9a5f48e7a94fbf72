"""Where a study's runs run: here, in a local worker pool, or as tasks on a Ray cluster.

A study made of many independent runs (seed 002's Table I, stages and EEG sweep,
``learn compare``'s learner x budget x accuracy batches, seed 001's participants) hands
them to an :class:`Engine` as one function and a list of argument tuples, and reads the
results back in the order of the jobs. Every run draws from its own named seed stream,
so an engine changes where and when the runs go, never a number they give: the same
seed writes the same results file under each engine (``tests/test_engine.py`` checks it
on a real local Ray cluster).

- :class:`LocalEngine` (``--engine local``, the default): with one job, the runs go one
  after another in this process; with more, in a pool of forked worker processes
  (:class:`concurrent.futures.ProcessPoolExecutor`) that end with this process.
- :class:`RayEngine` (``--engine ray [--address ADDR]``): each run is a Ray task
  (:func:`ray.remote`) on the cluster at ``ADDR`` (``ray start --head`` on the head
  node), or on a one-machine cluster that Ray starts when no address is given. Ray is
  the optional extra ``[ray]``; nothing here imports it until a Ray engine is made.

Nothing here schedules: the pool is the standard library's, the tasks are Ray's. What
is written here is the thin part no library does for us: the same ``imap`` over both, a
check that every Ray worker runs the code this command runs (a node with another
version would give other numbers), and Ray's errors turned into one line.

A Ray cluster runs whatever its clients send (cloudpickle): start it with Ray's token
authentication (on by default in Ray 2.61, the extra's floor), on the lab's own network,
and give its token to this command only (``RAY_AUTH_TOKEN_PATH``).
"""

from __future__ import annotations

import functools
import logging
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any, Protocol

from neurocoach._processes import dies_with_this_process
from neurocoach._validate import InputError, check_int, check_option

__all__ = ["ENGINES", "Engine", "LocalEngine", "RayEngine", "make_engine"]

logger = logging.getLogger(__name__)

#: The engines a command offers (``--engine``).
ENGINES = ("local", "ray")


class Engine(Protocol):
    """What a study asks of an engine."""

    #: ``"local"`` or ``"ray"`` (what a results file records).
    name: str
    #: True when jobs run in this process (their callbacks reach the caller).
    in_process: bool

    @property
    def workers(self) -> int:
        """How many jobs can run at once (to split work into enough parts)."""

    def imap(self, function: Callable[..., Any], jobs: Sequence[tuple], *,
             num_cpus: float = 1) -> Iterator[Any]:
        """``function(*job)`` for every job, yielded in the order of ``jobs``."""

    def describe(self) -> dict[str, Any]:
        """The engine as a results file records it."""

    def close(self) -> None:
        """Release the workers (a pool's processes, this client's Ray connection)."""

    def __enter__(self) -> Engine: ...

    def __exit__(self, *exc: object) -> None: ...


class LocalEngine:
    """Runs jobs in this process (``n_jobs=1``) or in ``n_jobs`` forked worker processes.

    Parameters
    ----------
    n_jobs : int
        Worker processes, 1-64; 1 runs every job here, one after another.
    """

    name = "local"

    def __init__(self, n_jobs: int = 1) -> None:
        self.n_jobs = check_int("n_jobs", n_jobs, min_value=1, max_value=64)
        self.in_process = self.n_jobs == 1
        self._pool = None

    @property
    def workers(self) -> int:
        return self.n_jobs

    def _executor(self):
        if self._pool is None:
            from concurrent.futures import ProcessPoolExecutor
            from multiprocessing import get_all_start_methods, get_context

            # fork where the platform has it: workers inherit what they need and do not
            # re-import the caller's main module (which spawn would run again)
            method = "fork" if "fork" in get_all_start_methods() else "spawn"
            # a worker ends with the run: a killed run leaves no worker computing for nobody
            self._pool = ProcessPoolExecutor(max_workers=self.n_jobs,
                                             mp_context=get_context(method),
                                             initializer=dies_with_this_process())
        return self._pool

    def imap(self, function: Callable[..., Any], jobs: Sequence[tuple], *,
             num_cpus: float = 1) -> Iterator[Any]:
        jobs = list(jobs)
        if self.in_process or not jobs:
            return (function(*job) for job in jobs)
        return self._executor().map(function, *zip(*jobs))

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "n_jobs": self.n_jobs}

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None

    def __enter__(self) -> LocalEngine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@functools.cache
def _this_code() -> tuple[str, str]:
    """neurocoach's version and a SHA-256 of its ``.py`` files (paths and contents): two
    processes with the same pair run the same code, edits not yet committed included."""
    import hashlib
    from pathlib import Path

    import neurocoach

    root = Path(neurocoach.__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode() + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return neurocoach.__version__, digest.hexdigest()


def _code_label(code: tuple) -> str:
    version, digest = code
    return f"{version} (source {digest[:12]})"


def _checked_call(expected: tuple, function: Callable[..., Any], *args: Any
                  ) -> Any:  # pragma: no cover (runs in a Ray worker)
    """Run ``function(*args)`` in a Ray worker, if this worker runs the driver's code."""
    here = _this_code()
    if here != expected:
        import socket

        raise InputError(f"the Ray worker on {socket.gethostname()} runs neurocoach "
                         f"{_code_label(here)}, this command {_code_label(expected)}: install "
                         "the same code on every node of the cluster, then restart it.")
    return function(*args)


class RayEngine:
    """Runs each job as a Ray task, on the cluster at ``address`` or a local one.

    Parameters
    ----------
    address : str, optional
        The cluster's address (``host:port`` of ``ray start --head``, ``auto``, or a
        ``ray://`` client address). None starts a new Ray instance on this machine (never
        one already running), which ends with this engine.

    Raises
    ------
    InputError
        Ray is not installed, or no cluster answers at ``address``, or it refused this
        client's token, or Ray failed to start or connect.

    Notes
    -----
    A task runs once (``max_retries=0``): a worker that dies fails the run with one line,
    and ``--resume`` continues it. Workers' log records stay in Ray's session logs
    (``/tmp/ray/session_*/logs`` on each node), not in the run's ``run.log``.
    """

    name = "ray"
    in_process = False

    def __init__(self, address: str | None = None) -> None:
        if address is not None and (not isinstance(address, str) or not address.strip()
                                    or any(c.isspace() for c in address)):
            raise InputError(f"--address must be a Ray cluster address such as "
                             f"127.0.0.1:6379; got {address!r}.", parameter="address")
        _check_reachable(address)  # before Ray, which would wait minutes on a silent port
        try:
            import ray
        except ImportError:
            raise InputError("--engine ray needs Ray: pip install 'neurocoach[ray]' (or "
                             "use --engine local).") from None
        self._ray = ray
        self.address = address
        self._owns = not ray.is_initialized()
        if self._owns:
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # nothing leaves the lab
            try:
                # "local": a new instance of our own, never a cluster found on the machine
                ray.init(address=address or "local", log_to_driver=False,
                         include_dashboard=False, logging_level=logging.WARNING)
            except ray.exceptions.AuthenticationError as err:  # a ConnectionError too
                raise InputError(f"--address {address}: the cluster refused this client "
                                 f"({_first_line(err)}); give it the cluster's token "
                                 "(RAY_AUTH_TOKEN_PATH).", parameter="address") from None
            except ConnectionError as err:
                raise InputError(f"--address {address}: no Ray cluster answers there "
                                 f"({_first_line(err)}); start one with `ray start --head` "
                                 "or check the address.", parameter="address") from None
            except (RuntimeError, ValueError) as err:  # e.g. another Ray version there
                raise InputError(f"--engine ray: Ray did not start or connect "
                                 f"({_first_line(err)}).", parameter="address") from None
        self._remote = ray.remote(_checked_call)
        self._code = _this_code()
        nodes = [n for n in ray.nodes() if n.get("Alive")]
        self._workers = max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._largest_node_cpus = max([int(n.get("Resources", {}).get("CPU", 0))
                                       for n in nodes] or [self._workers])

    @property
    def workers(self) -> int:
        return self._workers

    def imap(self, function: Callable[..., Any], jobs: Sequence[tuple], *,
             num_cpus: float = 1) -> Iterator[Any]:
        if num_cpus > self._largest_node_cpus:
            raise InputError(f"a job needs {num_cpus:g} CPUs and the cluster's largest node "
                             f"has {self._largest_node_cpus}: add a larger node or lower "
                             "--n-envs.", parameter="n_envs")
        return self._run(function, list(jobs), num_cpus)

    def _run(self, function: Callable[..., Any], jobs: list[tuple], num_cpus: float
             ) -> Iterator[Any]:
        ray = self._ray
        # no retries: a task whose worker died is an error to report, not a run to redo
        # quietly (a run continued from its checkpoint need not give the same numbers)
        remote = self._remote.options(num_cpus=num_cpus, max_retries=0)
        # an argument that many jobs share (a context, the measured tables) goes into
        # the object store once, not once per task
        counts: dict[int, int] = {}
        for job in jobs:
            for arg in job:
                counts[id(arg)] = counts.get(id(arg), 0) + 1
        shared: dict[int, Any] = {}
        refs: list = []
        done = 0
        try:
            for job in jobs:
                args = []
                for arg in job:
                    if counts[id(arg)] > 1 and not isinstance(arg, (int, float, str, bool,
                                                                    type(None))):
                        if id(arg) not in shared:
                            shared[id(arg)] = ray.put(arg)
                        args.append(shared[id(arg)])
                    else:
                        args.append(arg)
                refs.append(remote.remote(self._code, function, *args))
            for ref in refs:
                try:
                    result = ray.get(ref)
                except ray.exceptions.RayTaskError as err:
                    cause = err.cause
                    if isinstance(cause, InputError):
                        raise InputError(str(cause), parameter=cause.parameter) from None
                    raise cause if isinstance(cause, BaseException) else err
                except ray.exceptions.RayError as err:  # a worker or node died, OOM, ...
                    raise InputError(f"a Ray task failed ({type(err).__name__}: "
                                     f"{_first_line(err)}); what finished is kept: resume "
                                     "the run (--resume DIR) once the cluster is "
                                     "healthy.") from None
                done += 1
                yield result
        finally:
            for ref in refs[done:]:  # the caller stopped or failed: nothing runs for nobody
                ray.cancel(ref)  # force=True can trip a check in Ray 2.61's core worker

    def describe(self) -> dict[str, Any]:
        return {"name": self.name, "address": self.address, "workers": self.workers}

    def close(self) -> None:
        if self._owns and self._ray.is_initialized():
            self._ray.shutdown()
            self._owns = False

    def __enter__(self) -> RayEngine:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def _check_reachable(address: str | None, timeout_s: float = 5.0) -> None:
    """Refuse a ``host:port`` where nothing listens, in seconds (Ray itself waits for
    minutes before it gives up)."""
    import socket

    if address is None or address == "auto" or "://" in address:
        return
    host, sep, port = address.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise InputError(f"--address must be host:port (e.g. 127.0.0.1:6379), auto or a "
                         f"ray:// address; got {address!r}.", parameter="address")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s):
            pass
    except OSError as err:
        raise InputError(f"--address {address}: no Ray cluster answers there ({err}); start "
                         "one with `ray start --head` or check the address.",
                         parameter="address") from None


def _first_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return text[0] if text else type(err).__name__


def make_engine(name: str = "local", *, address: str | None = None,
                n_jobs: int = 1) -> LocalEngine | RayEngine:
    """The engine a command's ``--engine``, ``--address`` and ``--n-jobs`` ask for.

    Raises
    ------
    InputError
        An unknown engine, or ``address`` without ``--engine ray``.
    """
    check_option("--engine", name, ENGINES)
    if name == "local":
        if address is not None:
            raise InputError(f"--address {address} needs --engine ray (a local run uses "
                             "this machine's processes).", parameter="address")
        return LocalEngine(n_jobs)
    return RayEngine(address)
