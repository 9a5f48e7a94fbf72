"""One wording for bad input, everywhere in the package.

Every check raises :class:`InputError` (a ``ValueError``) whose message names the
parameter, says what is allowed and shows what was received. The library names its own
parameters (``size``, ``total_timesteps``); the error carries that name in
:attr:`InputError.parameter`, so the CLI can say which option it came from
(``--size``, ``--steps``). The CLI prints that one line and exits with status 2.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any


class InputError(ValueError):
    """A value given by the user is out of range or of the wrong kind.

    Parameters
    ----------
    message : str
        One line: the parameter, what is allowed, what was received.
    parameter : str, optional
        The parameter the message starts with, when it names one.
    """

    def __init__(self, message: str, parameter: str | None = None) -> None:
        super().__init__(message)
        self.parameter = parameter

    def renamed(self, name: str) -> InputError:
        """The same error with its leading parameter name replaced by ``name``."""
        message = str(self)
        if self.parameter and message.startswith(self.parameter):
            message = name + message[len(self.parameter):]
        return InputError(message, parameter=name)


def check_option(name: str, value: Any, allowed: Iterable[Any]) -> Any:
    """Return ``value`` if it is one of ``allowed``, else raise :class:`InputError`."""
    allowed = list(allowed)
    if value not in allowed:
        choices = ", ".join(repr(a) for a in allowed)
        raise InputError(f"{name} must be one of {choices}; got {value!r}.", parameter=name)
    return value


def check_int(
    name: str, value: Any, *, min_value: int | None = None, max_value: int | None = None
) -> int:
    """Return ``value`` as an int within ``[min_value, max_value]``, else raise."""
    if isinstance(value, bool) or not isinstance(value, (int,)) and not (
        hasattr(value, "__index__")
    ):
        raise InputError(f"{name} must be an integer; got {value!r}.", parameter=name)
    value = int(value)
    _check_range(name, value, min_value, max_value)
    return value


def check_float(
    name: str,
    value: Any,
    *,
    min_value: float | None = None,
    max_value: float | None = None,
    min_inclusive: bool = True,
    max_inclusive: bool = True,
) -> float:
    """Return ``value`` as a finite float within the given bounds, else raise."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number; got {value!r}.", parameter=name) from None
    if not math.isfinite(value):
        raise InputError(f"{name} must be finite; got {value!r}.", parameter=name)
    low_bad = min_value is not None and (
        value < min_value or (not min_inclusive and value == min_value)
    )
    high_bad = max_value is not None and (
        value > max_value or (not max_inclusive and value == max_value)
    )
    if low_bad or high_bad:
        lo = "-inf" if min_value is None else f"{min_value:g}"
        hi = "inf" if max_value is None else f"{max_value:g}"
        lb = "[" if min_inclusive else "("
        rb = "]" if max_inclusive else ")"
        raise InputError(f"{name} must lie in {lb}{lo}, {hi}{rb}; got {value:g}.", parameter=name)
    return value


def check_fraction(name: str, value: Any) -> float:
    """Return ``value`` as a float in [0, 1], else raise."""
    return check_float(name, value, min_value=0.0, max_value=1.0)


def _check_range(name: str, value: int, lo: int | None, hi: int | None) -> None:
    if (lo is not None and value < lo) or (hi is not None and value > hi):
        lo_s = "-inf" if lo is None else str(lo)
        hi_s = "inf" if hi is None else str(hi)
        raise InputError(f"{name} must lie in [{lo_s}, {hi_s}]; got {value}.", parameter=name)


MAX_SEED = 2**63 - 1


def parse_int(name: str, text: str, *, min_value: int | None = None,
              max_value: int | None = None) -> int:
    """Parse a command-line integer, e.g. ``--seed``, and check its range."""
    try:
        number = int(text)
    except (TypeError, ValueError):
        lo = "" if min_value is None else f" >= {min_value}"
        raise InputError(f"{name} must be an integer{lo}; got {text!r}.",
                         parameter=name) from None
    return check_int(name, number, min_value=min_value, max_value=max_value)


def stored_config(cls: type, data: Any, where: str) -> Any:
    """A configuration dataclass rebuilt from what a run stored, or one clear line.

    A run directory may come from another version of neurocoach, or have been edited: a
    key this version does not know, a missing one, or a value its checks refuse is an
    :class:`InputError` naming ``where`` instead of a ``TypeError`` traceback.

    Parameters
    ----------
    cls : type
        The frozen configuration dataclass (``Seed000Config``, ``Seed002Config``...).
    data : object
        The stored mapping of its fields.
    where : str
        What to name in the message (the run directory or the file).
    """
    import dataclasses

    if not isinstance(data, dict):
        raise InputError(f"{where}: the stored config is a {type(data).__name__}, not a "
                         "mapping; the run directory is damaged, start a new run.")
    known = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = sorted(set(data) - known)
    if unknown:
        raise InputError(f"{where}: the stored config has keys this version does not know "
                         f"({', '.join(map(repr, unknown))}); resume it with the neurocoach "
                         "that made it, or start a new run.")
    try:
        return cls(**data)
    except InputError as err:
        raise InputError(f"{where}: the stored config is refused ({err}); start a new "
                         "run.") from None
    except (TypeError, ValueError) as err:
        raise InputError(f"{where}: the stored config is not one this version can read "
                         f"({err}); start a new run.") from None
