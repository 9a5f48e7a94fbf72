"""Sealed checkpoints: a pickle-based file is loaded only if this user's runs wrote it.

Stable-Baselines3's ``model.zip`` (its ``data`` entry is cloudpickled), its replay
buffers and ``VecNormalize`` files, and joblib files run code when they are loaded, so a
run directory received from someone else must never be resumed or rendered as it is.
When a checkpoint is written, :func:`seal_files` records the SHA-256 of every file in
it, and a seal: an HMAC-SHA256 of those digests under a key that belongs to the user
who ran it (:func:`user_key`). Before anything in a checkpoint is loaded,
:func:`check_sealed` recomputes the digests and the seal, and refuses, with one line,
a file that changed, a file added or missing, or a record sealed with another key: a
directory written on another account or machine, or edited. A plain digest alone
would not do: whoever sends a directory can recompute it.

The key is 32 random bytes in ``$NEUROCOACH_HOME/run.key`` (default
``~/.config/neurocoach/run.key``, mode 0600), created on first use; setting
``NEUROCOACH_RUN_KEY`` (hex) instead lets one person share the key between their own
machines. Written by hand over :mod:`hashlib`, :mod:`hmac` and :mod:`secrets`: no
maintained library seals a directory of files this way.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import os
import secrets
from pathlib import Path
from typing import Any

from neurocoach._validate import InputError

__all__ = ["check_sealed", "file_sha256", "seal_files", "user_key"]

_KEY_BYTES = 32
_CHUNK = 1 << 20


def file_sha256(path: str | Path) -> str:
    """The SHA-256 of a file's bytes, hex."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(_CHUNK), b""):
            digest.update(block)
    return digest.hexdigest()


def _key_path() -> Path:
    home = os.environ.get("NEUROCOACH_HOME")
    base = Path(home) if home else Path.home() / ".config" / "neurocoach"
    return base / "run.key"


def user_key() -> bytes:
    """This user's sealing key (``NEUROCOACH_RUN_KEY``, or the key file, made once)."""
    text = os.environ.get("NEUROCOACH_RUN_KEY")
    if text:
        try:
            key = bytes.fromhex(text.strip())
        except ValueError:
            raise InputError("NEUROCOACH_RUN_KEY must be hexadecimal (64 digits); got "
                             f"{len(text)} characters that are not.") from None
        if len(key) < 16:
            raise InputError(f"NEUROCOACH_RUN_KEY must hold at least 16 bytes; got {len(key)}.")
        return key
    path = _key_path()
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as handle:
            handle.write(secrets.token_hex(_KEY_BYTES) + "\n")
    return bytes.fromhex(path.read_text().strip())


def _tag(files: dict[str, str], context: str) -> str:
    message = json.dumps({"context": context, "files": files}, sort_keys=True).encode()
    return hmac.new(user_key(), message, hashlib.sha256).hexdigest()


def seal_files(directory: str | Path, context: str, *, exclude: tuple[str, ...] = ()
               ) -> dict[str, Any]:
    """The seal of every file in ``directory`` (not its subfolders), to store beside them.

    Parameters
    ----------
    directory : str or Path
        The checkpoint, with every file written.
    context : str
        What the files are (e.g. the run's id): a seal does not verify elsewhere.
    exclude : tuple of str
        Files left out (the record's own file).

    Returns
    -------
    dict
        ``files`` (name -> SHA-256), ``context`` and ``seal`` (the HMAC), JSON.
    """
    directory = Path(directory)
    files = {p.name: file_sha256(p) for p in sorted(directory.iterdir())
             if p.is_file() and p.name not in exclude}
    return {"files": files, "context": context, "seal": _tag(files, context)}


def check_sealed(directory: str | Path, record: Any, context: str, *,
                 exclude: tuple[str, ...] = ()) -> None:
    """Refuse a checkpoint whose files are not the ones this user's run sealed.

    Raises
    ------
    InputError
        One line: what differs, and that pickle-based files are safe from your own runs
        only.
    """
    directory = Path(directory)
    why = ("pickle-based files run code when loaded: resume or load only runs of your "
           "own (see docs/security.md)")
    if not isinstance(record, dict) or not isinstance(record.get("files"), dict) \
            or not isinstance(record.get("seal"), str):
        raise InputError(f"{directory}: the checkpoint has no seal of its files; {why}.")
    files = {str(k): str(v) for k, v in record["files"].items()}
    if record.get("context") != context or not hmac.compare_digest(
            _tag(files, context), record["seal"]):
        raise InputError(f"{directory}: the checkpoint was sealed by another user or "
                         f"machine, or for another run; {why}.")
    present = {p.name for p in directory.iterdir() if p.is_file() and p.name not in exclude}
    if present != set(files):
        extra = sorted(present - set(files)) or sorted(set(files) - present)
        raise InputError(f"{directory}: {extra[0]} was added or removed after the "
                         f"checkpoint was sealed; {why}.")
    for name, expected in sorted(files.items()):
        if not hmac.compare_digest(file_sha256(directory / name), expected):
            raise InputError(f"{directory / name}: changed since the checkpoint was "
                             f"sealed (SHA-256 differs); {why}.")
