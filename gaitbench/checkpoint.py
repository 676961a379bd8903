"""Checkpoints that only this user's gaitbench can have written: signed pickles.

A checkpoint holds the optimiser's whole state (a pymoo ``Algorithm`` with its random
generators), which only a pickle reproduces bit-identically for every optimiser. Unpickling
runs whatever code the file names, so a checkpoint downloaded from a shared tracking server
could run anything on the machine of whoever resumes it. Every checkpoint is therefore signed
with HMAC-SHA256 under a secret key kept in the user's config directory, and the signature is
verified before a single byte is unpickled. A file that is unsigned, signed by a key that is
neither the user's nor one the user chose to trust, modified, truncated or empty is refused
with one line saying which of these it is.

To trust a colleague's checkpoints, copy their key file (``checkpoint.key``) into
``<config dir>/trusted-keys/<name>.key`` (``docs/failures.md``).
"""

from __future__ import annotations

import hashlib
import hmac
import os
import pickle
import secrets
from pathlib import Path
from typing import Any

#: The first bytes of every checkpoint: a signed file announces itself before any pickle.
MAGIC = b"gaitbench-checkpoint"
FORMAT_VERSION = 1
KEY_FILE = "checkpoint.key"
TRUSTED_KEYS = "trusted-keys"


class CheckpointError(ValueError):
    """A checkpoint that must not, or cannot, be loaded; the message says why in one line."""


def config_dir() -> Path:
    """``$GAITBENCH_CONFIG_DIR``, else ``$XDG_CONFIG_HOME/gaitbench``, else ``~/.config/...``."""
    if os.environ.get("GAITBENCH_CONFIG_DIR"):
        return Path(os.environ["GAITBENCH_CONFIG_DIR"]).expanduser()
    base = os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config"
    return Path(base).expanduser() / "gaitbench"


def key_id(key: bytes) -> str:
    """A short public name for a key: it tells which key signed a file without revealing it."""
    return hashlib.sha256(key).hexdigest()[:16]


def own_key() -> bytes:
    """This user's signing key, created on first use (mode 0600, never overwritten)."""
    folder = config_dir()
    path = folder / KEY_FILE
    if not path.is_file():
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        tmp = folder / f".{KEY_FILE}.{os.getpid()}.{secrets.token_hex(4)}"
        descriptor = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(descriptor, "wb") as handle:
            handle.write(secrets.token_bytes(32))
        try:
            os.link(tmp, path)  # fails if another process created the key first: keep theirs
        except FileExistsError:
            pass
        finally:
            tmp.unlink()
    return path.read_bytes()


def trusted_keys() -> dict[str, bytes]:
    """Key id -> key: the user's own and every key they put in ``trusted-keys/``."""
    keys = {}
    for path in sorted((config_dir() / TRUSTED_KEYS).glob("*.key")):
        key = path.read_bytes()
        keys[key_id(key)] = key
    key = own_key()
    keys[key_id(key)] = key
    return keys


def _signature(key: bytes, payload: bytes) -> str:
    return hmac.new(key, payload, hashlib.sha256).hexdigest()


def dump(obj: Any, path: Path) -> None:
    """Sign and write atomically: write beside, then rename over, so a kill never leaves half."""
    key = own_key()
    payload = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    header = b"%s %d %s %s\n" % (
        MAGIC,
        FORMAT_VERSION,
        key_id(key).encode(),
        _signature(key, payload).encode(),
    )
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as handle:
        handle.write(header + payload)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def load(path: Path) -> Any:
    """The object in a checkpoint, once its signature proves a trusted key wrote it."""
    try:
        data = Path(path).read_bytes()
    except OSError as error:
        raise CheckpointError(f"checkpoint {path} cannot be read: {error.strerror}") from None
    if not data:
        raise CheckpointError(f"checkpoint {path} is empty (the run was killed while starting?)")
    if not data.startswith(MAGIC):
        if data[:1] == b"\x80":
            raise CheckpointError(
                f"checkpoint {path} is an unsigned pickle (written by gaitbench before signed "
                "checkpoints, or by someone else); unpickling it could run any code, so it is "
                "not loaded: start the run again (docs/failures.md)"
            )
        raise CheckpointError(f"checkpoint {path} is not a gaitbench checkpoint")
    header, newline, payload = data.partition(b"\n")
    fields = header.split(b" ")
    if not newline or len(fields) != 4:
        raise CheckpointError(f"checkpoint {path} is truncated ({len(data)} bytes)")
    _, version, signer, signature = (field.decode("ascii", "replace") for field in fields)
    if version != str(FORMAT_VERSION):
        raise CheckpointError(
            f"checkpoint {path} has format version {version}; this gaitbench reads "
            f"version {FORMAT_VERSION}"
        )
    key = trusted_keys().get(signer)
    if key is None:
        raise CheckpointError(
            f"checkpoint {path} was signed by key {signer}, which is neither yours nor a trusted "
            f"one; to trust it, copy its owner's {KEY_FILE} into {config_dir() / TRUSTED_KEYS}/"
        )
    if not hmac.compare_digest(_signature(key, payload), signature):
        raise CheckpointError(
            f"checkpoint {path} does not match its signature: it was modified or is truncated"
        )
    return pickle.loads(payload)
