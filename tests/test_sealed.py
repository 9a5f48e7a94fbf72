"""Sealed checkpoints: pickle-based files load only when this user's run wrote them."""

import json
import os

import pytest

from neurocoach._validate import InputError
from neurocoach.store.sealed import check_sealed, file_sha256, seal_files, user_key


def _checkpoint(tmp_path):
    ckpt = tmp_path / "checkpoint"
    ckpt.mkdir()
    (ckpt / "model.zip").write_bytes(b"model bytes")
    (ckpt / "vecnormalize.pkl").write_bytes(b"normaliser bytes")
    record = seal_files(ckpt, "ddpg-s1-default_0.1-seed0", exclude=("state.json",))
    (ckpt / "state.json").write_text(json.dumps({"timesteps": 8, "sealed": record}))
    return ckpt, record


def test_the_seal_holds_each_files_sha256(tmp_path):
    ckpt, record = _checkpoint(tmp_path)
    import hashlib

    assert record["files"]["model.zip"] == hashlib.sha256(b"model bytes").hexdigest()
    assert file_sha256(ckpt / "vecnormalize.pkl") == record["files"]["vecnormalize.pkl"]
    check_sealed(ckpt, record, "ddpg-s1-default_0.1-seed0", exclude=("state.json",))


@pytest.mark.parametrize("damage, message", [
    (lambda c: (c / "model.zip").write_bytes(b"their code"), "changed since"),
    (lambda c: (c / "replay_buffer.pkl").write_bytes(b"extra"), "added or removed"),
    (lambda c: (c / "vecnormalize.pkl").unlink(), "added or removed"),
])
def test_a_changed_added_or_missing_file_is_refused(tmp_path, damage, message):
    ckpt, record = _checkpoint(tmp_path)
    damage(ckpt)
    with pytest.raises(InputError, match=message):
        check_sealed(ckpt, record, "ddpg-s1-default_0.1-seed0", exclude=("state.json",))


def test_a_directory_sealed_with_another_key_is_refused(tmp_path, monkeypatch):
    # what someone else's run directory looks like: digests that match, their own key
    ckpt, record = _checkpoint(tmp_path)
    monkeypatch.setenv("NEUROCOACH_RUN_KEY", "ab" * 32)
    with pytest.raises(InputError, match="another user or machine"):
        check_sealed(ckpt, record, "ddpg-s1-default_0.1-seed0", exclude=("state.json",))


def test_a_recomputed_plain_digest_does_not_pass(tmp_path):
    ckpt, record = _checkpoint(tmp_path)
    (ckpt / "model.zip").write_bytes(b"their code")
    forged = dict(record, files=dict(record["files"], **{"model.zip": file_sha256(
        ckpt / "model.zip")}))
    with pytest.raises(InputError, match="another user or machine"):
        check_sealed(ckpt, forged, "ddpg-s1-default_0.1-seed0", exclude=("state.json",))


def test_a_seal_for_another_run_or_none_is_refused(tmp_path):
    ckpt, record = _checkpoint(tmp_path)
    with pytest.raises(InputError, match="another user or machine, or for another run"):
        check_sealed(ckpt, record, "ppo-s1-default_0.1-seed0", exclude=("state.json",))
    with pytest.raises(InputError, match="no seal"):
        check_sealed(ckpt, None, "ddpg-s1-default_0.1-seed0")


def test_the_key_is_made_once_and_private(tmp_path, monkeypatch):
    monkeypatch.setenv("NEUROCOACH_HOME", str(tmp_path / "home"))
    key = user_key()
    path = tmp_path / "home" / "run.key"
    assert len(key) == 32 and user_key() == key
    assert oct(os.stat(path).st_mode & 0o777) == "0o600"
    monkeypatch.setenv("NEUROCOACH_RUN_KEY", "not hex")
    with pytest.raises(InputError, match="hexadecimal"):
        user_key()
