"""Test-wide settings: the run-sealing key lives in a temporary home, never the user's."""

import pytest


@pytest.fixture(autouse=True, scope="session")
def _sealing_key_home(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.setenv("NEUROCOACH_HOME", str(tmp_path_factory.mktemp("neurocoach-home")))
    mp.delenv("NEUROCOACH_RUN_KEY", raising=False)
    yield
    mp.undo()
