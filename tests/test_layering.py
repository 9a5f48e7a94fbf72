"""The design's import rules: learners never see EEG, worlds never see learners."""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "neurocoach"


def imported_modules(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            yield node.module


@pytest.mark.parametrize("package, forbidden", [("learn", "eeg"), ("world", "learn")])
def test_package_never_imports_the_forbidden_one(package, forbidden):
    files = sorted((SRC / package).rglob("*.py"))
    assert files
    offenders = [
        f"{path.relative_to(SRC)} imports {module}"
        for path in files
        for module in imported_modules(path)
        if module == f"neurocoach.{forbidden}" or module.startswith(f"neurocoach.{forbidden}.")
    ]
    assert offenders == []
