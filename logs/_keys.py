"""MAVLink 2 signing keys on disk: 32 secret bytes as 64 hex characters, readable by the owner
only.

The secret is the one thing a recording must never hold: the recorder stores signed frames
(whose signature proves nothing without the key), never the key itself.
"""

from __future__ import annotations

import os
import secrets
import stat
from pathlib import Path

from logs._errors import KeyFileError

KEY_BYTES = 32


def generate_key_file(path: str | Path, *, overwrite: bool = False) -> Path:
    """Write a new random key to ``path`` with mode 0600 and return the path.

    Raises
    ------
    KeyFileError
        When the file exists and ``overwrite`` is False (a key in use must not be replaced
        by accident: every vehicle holding it would stop listening).
    """
    p = Path(path)
    flags = os.O_WRONLY | os.O_CREAT | (os.O_TRUNC if overwrite else os.O_EXCL)
    try:
        fd = os.open(p, flags, 0o600)
    except FileExistsError:
        raise KeyFileError(path=str(p), reason="exists; pass overwrite to replace it") from None
    except OSError as exc:
        raise KeyFileError(path=str(p), reason=f"cannot create: {exc.strerror}") from None
    with os.fdopen(fd, "w") as f:
        os.fchmod(f.fileno(), 0o600)
        f.write(secrets.token_hex(KEY_BYTES) + "\n")
    return p


def read_key_file(path: str | Path) -> bytes:
    """The 32-byte secret in a key file.

    Raises
    ------
    KeyFileError
        When the file is missing, readable by others than its owner, or not 64 hex digits.
    """
    p = Path(path)
    try:
        mode = p.stat().st_mode
        text = p.read_text(encoding="ascii").strip()
    except FileNotFoundError:
        raise KeyFileError(path=str(p), reason="no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise KeyFileError(path=str(p), reason=f"cannot read: {exc}") from None
    if mode & (stat.S_IRWXG | stat.S_IRWXO):
        raise KeyFileError(
            path=str(p), reason=f"mode {stat.S_IMODE(mode):o} lets others read it; chmod 600"
        )
    if len(text) != 2 * KEY_BYTES:
        raise KeyFileError(
            path=str(p), reason=f"expected {2 * KEY_BYTES} hex digits, found {len(text)} characters"
        )
    try:
        return bytes.fromhex(text)
    except ValueError:
        raise KeyFileError(path=str(p), reason="not hexadecimal") from None
