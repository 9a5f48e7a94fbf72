"""Run directories and results files: never overwritten, written whole, readable."""

import json
import os
import stat

import pytest

from neurocoach._validate import InputError
from neurocoach.store.run_dir import new_run_dir, write_json_exclusive


def test_results_file_is_whole_readable_and_never_overwritten(tmp_path):
    path = tmp_path / "results.json"
    old = os.umask(0o022)
    try:
        write_json_exclusive(path, {"rate": 0.5})
    finally:
        os.umask(old)
    assert json.loads(path.read_text()) == {"rate": 0.5}
    assert stat.S_IMODE(path.stat().st_mode) == 0o644  # not mkstemp's 0600
    with pytest.raises(InputError, match="never overwritten"):
        write_json_exclusive(path, {"rate": 0.9})
    assert json.loads(path.read_text()) == {"rate": 0.5}
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]  # no temporary left


def test_a_directory_that_holds_anything_is_refused(tmp_path):
    (tmp_path / "x").write_text("keep me")
    with pytest.raises(InputError):
        new_run_dir(tmp_path, "demo")
    assert (tmp_path / "x").read_text() == "keep me"
