"""What every command shares: library parameter names turned into the command's options.

The library names its parameters (``size``, ``total_timesteps``) in its errors
(:attr:`neurocoach._validate.InputError.parameter`); a command says which option gives
each (``--size``, ``--steps``) and :func:`as_options` renames them in the one line the
user sees.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any

import typer

from neurocoach._validate import InputError

if TYPE_CHECKING:
    from neurocoach.engine import Engine

__all__ = ["address_option", "as_options", "check_out_or_resume", "engine_option",
           "open_engine"]


@contextmanager
def as_options(options: Mapping[str, str]) -> Iterator[None]:
    """Rename a library parameter to the command's option in the errors raised inside.

    Parameters
    ----------
    options : mapping of str to str
        Library parameter -> option, e.g. ``{"total_timesteps": "--steps"}``. A
        parameter with an index (``learners[i]``) is looked up without it.

    Examples
    --------
    >>> from neurocoach._validate import check_int
    >>> try:
    ...     with as_options({"n_seeds": "--n-seeds"}):
    ...         check_int("n_seeds", 0, min_value=1)
    ... except InputError as err:
    ...     print(err)
    --n-seeds must lie in [1, inf]; got 0.
    """
    try:
        yield
    except InputError as err:
        name = (err.parameter or "").split("[")[0]
        if name in options:
            raise err.renamed(options[name]) from None
        raise


def check_out_or_resume(out: object, resume: object, what: str = "run") -> None:
    """Refuse ``--out`` and ``--resume`` given together, in one line.

    ``what`` names what the command makes (``"run"``, ``"session"``).
    """
    if out is not None and resume is not None:
        raise InputError(f"give either --out (a new {what}) or --resume (a stopped {what}), "
                         "not both.")


def engine_option() -> Any:
    """The ``--engine local|ray`` option of a command whose runs an engine can spread."""
    return typer.Option("local", "--engine", help="Where the runs go: local (this "
                        "machine) or ray (Ray tasks on a cluster; the \\[ray] extra).")


def address_option() -> Any:
    """The ``--address`` option that goes with :func:`engine_option`."""
    return typer.Option(None, "--address", help="With --engine ray: the cluster's address "
                        "(host:port of `ray start --head`); default: a Ray instance on "
                        "this machine.")


def open_engine(engine: str, address: str | None, n_jobs: int = 1) -> Engine:
    """The engine of ``--engine`` and ``--address``, connected (bad input: one line, before
    anything is written). Close it when the work ends (it is a context manager)."""
    from neurocoach.engine import make_engine

    with as_options({"address": "--address", "n_jobs": "--n-jobs"}):
        return make_engine(engine, address=address, n_jobs=n_jobs)
