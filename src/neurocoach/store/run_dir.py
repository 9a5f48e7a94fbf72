"""Run directories: created fresh, never overwritten; results written whole or not at all."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable
from datetime import datetime
from importlib import metadata
from pathlib import Path
from typing import Any, BinaryIO

from neurocoach._validate import InputError

RESULTS_FILENAME = "results.json"
_PARTIAL = ".tmp"  # the suffix of write_exclusive's temporary files
_PACKAGES = ("neurocoach", "numpy", "scipy", "scikit-learn", "mne", "PyWavelets",
             "gymnasium", "mujoco", "dm-control", "gymnasium-robotics", "matplotlib",
             "torch", "stable-baselines3", "sb3-contrib", "mne-lsl")


def new_run_dir(out: Path | None, prefix: str, *, resumable: bool = False) -> Path:
    """Create and return the run directory.

    ``out`` may name a directory that does not exist yet or an empty one; a directory
    that holds anything is refused, so nothing is ever overwritten. Without ``out`` a
    fresh ``runs/<prefix>-<timestamp>`` is made. ``resumable`` commands mention
    ``--resume`` in the refusal.
    """
    if out is None:
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        out = Path("runs") / f"{prefix}-{stamp}"
        n = 1
        while out.exists():
            n += 1
            out = Path("runs") / f"{prefix}-{stamp}-{n}"
    out = Path(out)
    too_long = [p.name for p in (out, *out.parents) if len(os.fsencode(p.name)) > 255]
    if too_long:  # before any stat of it, which would fail
        raise InputError(f"--out: the name {too_long[0][:40]!r}... is "
                         f"{len(os.fsencode(too_long[0]))} bytes; a file name holds at most "
                         "255: choose a shorter one.")
    if out.is_symlink():  # followed, a run would land where the link points
        target = "nothing" if not out.exists() else str(out.resolve())
        raise InputError(f"--out {out} is a symbolic link (to {target}); give the directory "
                         "itself, a new or empty one.")
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file; give a new or empty directory.")
    if out.is_dir() and any(out.iterdir()):
        hint = ", or continue a stopped run with --resume" if resumable else ""
        raise InputError(f"--out {out} already holds files; choose a new directory{hint}.")
    ancestor = next((p for p in (out, *out.parents) if p.exists()), Path("."))
    if not ancestor.is_dir():
        raise InputError(f"--out {out}: {ancestor} is a file, not a directory; choose a "
                         "directory under a directory.")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise InputError(f"--out {out}: {ancestor} is not writable by this user; choose a "
                         "directory you can write (or give --out where the default runs/ "
                         "cannot go).")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:  # a read-only file system, a full disk, a race
        raise InputError(f"--out {out} cannot be created ({err.strerror or err}); choose "
                         "another directory.") from None
    global last_created
    last_created = out
    return out


#: The run directory :func:`new_run_dir` made last in this process (what an interrupted
#: command names in its last words).
last_created: Path | None = None


def check_resumable(run_dir: Path, option: str = "--resume") -> None:
    """Refuse, before any work, a run directory this user cannot write.

    A resumed run writes its store, its checkpoints and its results into ``run_dir``:
    a read-only directory (or a read-only file inside it) would otherwise fail after
    minutes of work. Only the directory tree is looked at; nothing is written.
    """
    run_dir = Path(run_dir)
    for folder, dirs, files in os.walk(run_dir):
        for path in [Path(folder)] + [Path(folder) / f for f in files]:
            mode = os.W_OK | (os.X_OK if path.is_dir() else 0)
            if not path.is_symlink() and not os.access(path, mode):
                raise InputError(f"{option} {run_dir}: {path} is not writable by this user; "
                                 "make the run directory writable (chmod -R u+w) or copy "
                                 "it, then resume.")


def finite_json(value: Any) -> Any:
    """Replace NaN and infinities (not JSON) by None, recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite_json(v) for v in value]
    return value


def write_json_exclusive(path: Path, data: dict[str, Any]) -> None:
    """Write ``data`` as JSON to ``path`` atomically; refuse if ``path`` exists."""
    def write(handle) -> None:
        text = json.dumps(finite_json(data), indent=2, sort_keys=True, allow_nan=False)
        handle.write(text.encode() + b"\n")

    write_exclusive(path, write)


def write_exclusive(path: Path, write: Callable[[BinaryIO], None]) -> None:
    """Write a file atomically with ``write(handle)``; refuse if ``path`` exists.

    The bytes go to a temporary file in the same directory, which is then linked to
    ``path`` (an operation that fails if ``path`` exists), so a reader, or a run resumed
    after a crash, sees either no file or the whole file.

    Parameters
    ----------
    path : Path
        The file to create.
    write : callable
        ``write(handle)`` writes the bytes to a binary file handle.

    Raises
    ------
    InputError
        If ``path`` exists (before or while writing).
    """
    path = Path(path)
    if path.exists():
        raise InputError(f"{path} already exists; it is never overwritten.")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=_PARTIAL)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; results are for all to read
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise InputError(f"{path} already exists; it is never overwritten.") from None
    finally:
        os.unlink(tmp)


def remove_partial_writes(path: Path) -> None:
    """Remove the temporary files that :func:`write_exclusive` calls for ``path`` left
    behind (a process killed while it wrote them).

    Parameters
    ----------
    path : Path
        The file those writes were for.
    """
    path = Path(path)
    for partial in path.parent.glob(f".{path.name}.*{_PARTIAL}"):
        partial.unlink(missing_ok=True)


def versions() -> dict[str, str]:
    """Return the installed versions of the packages a result depends on."""
    out = {}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def code_version() -> dict[str, Any]:
    """The code a result was measured with: neurocoach's version and, when it runs from a
    git checkout, the commit and whether the tree held uncommitted changes.

    ``git_commit`` and ``git_dirty`` are None outside a checkout (an installed wheel) or
    without git; nothing is ever written.
    """
    import subprocess

    from neurocoach import __version__

    out: dict[str, Any] = {"neurocoach": __version__, "git_commit": None, "git_dirty": None}
    here = Path(__file__).resolve().parent
    try:
        top = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=here,
                             capture_output=True, text=True, timeout=10)
        # neurocoach's own checkout only (an installed copy may sit in another repository)
        if top.returncode != 0 or Path(top.stdout.strip()).resolve() / "src" / "neurocoach" \
                != here.parent:
            return out
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True,
                                text=True, timeout=10)
        if commit.returncode != 0:
            return out
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                cwd=here, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return out
    out["git_commit"] = commit.stdout.strip() or None
    out["git_dirty"] = bool(status.stdout.strip()) if status.returncode == 0 else None
    return out
