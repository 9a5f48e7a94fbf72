"""What every command shares: library parameter names turned into the command's options.

The library names its parameters (``size``, ``total_timesteps``) in its errors
(:attr:`neurocoach._validate.InputError.parameter`); a command says which option gives
each (``--size``, ``--steps``) and :func:`as_options` renames them in the one line the
user sees.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager

from neurocoach._validate import InputError

__all__ = ["as_options", "check_out_or_resume"]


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
