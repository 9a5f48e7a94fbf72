"""Run many command lines as processes forked from one warmed-up interpreter.

Each row runs in a child process of its own, through ``neurocoach.cli.main`` (the
``neurocoach`` console script's entry point, so the same exit status and the same stderr),
with the working directory given; an exception that escapes is printed as Python would
print it, with its traceback, and exits 1. The heavy imports happen once, before the
first fork, so a table of bad inputs costs a fraction of a second a row instead of a
fresh interpreter's seconds.

    python tests/cli_driver.py < {"cwd": DIR, "rows": [[arg, ...], ...]}

prints a JSON list, one ``{"code", "stderr", "tree_changed"}`` per row.
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from pathlib import Path


def tree(root: Path) -> dict[str, str]:
    """Every path under ``root`` with what it is: a file's digest, a link's target."""
    out = {}
    for path in sorted(root.rglob("*")):
        key = str(path.relative_to(root))
        if path.is_symlink():
            out[key] = "link->" + os.readlink(path)
        elif path.is_file():
            out[key] = hashlib.sha256(path.read_bytes()).hexdigest()
        else:
            out[key] = "dir"
    return out


def probe(args: list[str]) -> int:
    """A stand-in entry point that misbehaves on purpose (the driver's own test)."""
    if args[0] == "raise":
        raise RuntimeError("a bug")
    Path(args[1]).write_text("written")
    return 2


def _child(args: list[str], cwd: str, write_fd: int, entry: str) -> None:
    import traceback

    if entry == "probe":
        main = probe
    else:
        from neurocoach.cli import main

    os.dup2(write_fd, 2)
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
    os.chdir(cwd)
    try:
        code = main(args)
    except SystemExit as err:
        code = err.code if isinstance(err.code, int) else 1
    except BaseException:  # noqa: BLE001 (what the interpreter would print)
        traceback.print_exc()
        code = 1
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(int(code or 0))


def run_rows(rows: list[list[str]], cwd: str, entry: str = "neurocoach") -> list[dict]:
    import torch  # noqa: F401 (seed 002's resume imports it: once, not per row)

    import neurocoach.cli  # noqa: F401
    import neurocoach.experiments.decode.benchmark  # noqa: F401
    import neurocoach.experiments.live.session  # noqa: F401
    import neurocoach.experiments.seed000.study  # noqa: F401
    import neurocoach.experiments.seed002.study  # noqa: F401

    results = []
    for args in rows:
        before = tree(Path(cwd))
        read_fd, write_fd = os.pipe()
        pid = os.fork()
        if pid == 0:
            os.close(read_fd)
            _child(args, cwd, write_fd, entry)
        os.close(write_fd)
        err = b""
        while chunk := os.read(read_fd, 65536):
            err += chunk
        os.close(read_fd)
        _, status = os.waitpid(pid, 0)
        results.append({"code": os.waitstatus_to_exitcode(status),
                        "stderr": err.decode(errors="replace"),
                        "tree_changed": tree(Path(cwd)) != before})
    return results


if __name__ == "__main__":
    spec = json.loads(sys.stdin.read())
    print(json.dumps(run_rows(spec["rows"], spec["cwd"], spec.get("entry", "neurocoach"))))
