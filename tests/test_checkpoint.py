"""Signed checkpoints: nothing is unpickled unless this user's (or a trusted) key signed it."""

import os
import pickle
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from gaitbench import checkpoint


class CreatesFile:
    """A pickle that, when loaded, creates a file: what an attacker would plant."""

    def __init__(self, target: Path) -> None:
        self.target = target

    def __reduce__(self):
        return (Path.touch, (self.target,))


@pytest.fixture
def user(tmp_path, monkeypatch) -> Path:
    folder = tmp_path / "alice"
    monkeypatch.setenv("GAITBENCH_CONFIG_DIR", str(folder))
    return folder


def test_round_trip_and_key_is_private(user, tmp_path):
    path = tmp_path / "checkpoint.pkl"
    checkpoint.dump({"a": [1, 2.5]}, path)
    assert checkpoint.load(path) == {"a": [1, 2.5]}
    mode = stat.S_IMODE((user / checkpoint.KEY_FILE).stat().st_mode)
    assert mode == 0o600
    assert stat.S_IMODE(user.stat().st_mode) == 0o700


def test_unsigned_pickle_is_refused_and_never_run(user, tmp_path):
    marker = tmp_path / "pwned"
    path = tmp_path / "checkpoint.pkl"
    path.write_bytes(pickle.dumps(CreatesFile(marker)))
    with pytest.raises(checkpoint.CheckpointError, match="unsigned pickle"):
        checkpoint.load(path)
    assert not marker.exists()


def test_foreign_key_is_refused_until_trusted(user, tmp_path, monkeypatch):
    path = tmp_path / "checkpoint.pkl"
    bob = tmp_path / "bob"
    monkeypatch.setenv("GAITBENCH_CONFIG_DIR", str(bob))
    checkpoint.dump({"from": "bob"}, path)
    monkeypatch.setenv("GAITBENCH_CONFIG_DIR", str(user))
    bob_id = checkpoint.key_id((bob / checkpoint.KEY_FILE).read_bytes())
    with pytest.raises(checkpoint.CheckpointError, match=f"signed by key {bob_id}"):
        checkpoint.load(path)
    trusted = user / checkpoint.TRUSTED_KEYS
    trusted.mkdir(parents=True)
    (trusted / "bob.key").write_bytes((bob / checkpoint.KEY_FILE).read_bytes())
    assert checkpoint.load(path) == {"from": "bob"}


def test_modified_payload_is_refused_and_never_run(user, tmp_path):
    """A signed file whose payload is swapped for a malicious pickle fails the signature."""
    marker = tmp_path / "pwned"
    path = tmp_path / "checkpoint.pkl"
    checkpoint.dump({"ok": True}, path)
    header = path.read_bytes().partition(b"\n")[0]
    path.write_bytes(header + b"\n" + pickle.dumps(CreatesFile(marker)))
    with pytest.raises(checkpoint.CheckpointError, match="does not match its signature"):
        checkpoint.load(path)
    assert not marker.exists()


@pytest.mark.parametrize(
    "cut,message",
    [(0, "is empty"), (10, "not a gaitbench checkpoint"), (40, "truncated"), (-5, "signature")],
)
def test_truncated_files_are_named(user, tmp_path, cut, message):
    path = tmp_path / "checkpoint.pkl"
    checkpoint.dump(list(range(1000)), path)
    data = path.read_bytes()
    path.write_bytes(data[:cut])
    if cut == 10:
        path.write_bytes(b"not-a-checkpoint")
    with pytest.raises(checkpoint.CheckpointError, match=message):
        checkpoint.load(path)


@pytest.mark.slow
def test_concurrent_first_use_agrees_on_one_key(user, tmp_path):
    """Four processes creating the key at once all end up signing with the same key."""
    code = "from gaitbench import checkpoint; print(checkpoint.key_id(checkpoint.own_key()))"
    env = {**os.environ, "GAITBENCH_CONFIG_DIR": str(user)}
    processes = [
        subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(4)
    ]
    ids = {process.communicate(timeout=60)[0].strip() for process in processes}
    assert len(ids) == 1
    assert ids == {checkpoint.key_id((user / checkpoint.KEY_FILE).read_bytes())}
