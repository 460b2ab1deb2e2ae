import os
import stat

import pytest

from gcs.cli import main
from logs import KEY_BYTES, KeyFileError, generate_key_file, read_key_file


def test_keygen_writes_a_private_key_that_reads_back(tmp_path, capsys):
    path = tmp_path / "fleet.key"
    assert main(["keygen", str(path)]) == 0
    assert stat.S_IMODE(path.stat().st_mode) == 0o600
    key = read_key_file(path)
    assert len(key) == KEY_BYTES
    assert path.read_text().strip() == key.hex()
    assert "mode 600" in capsys.readouterr().out


def test_keygen_never_replaces_a_key_by_accident(tmp_path, capsys):
    path = generate_key_file(tmp_path / "k")
    before = path.read_bytes()
    assert main(["keygen", str(path)]) == 1
    assert "exists" in capsys.readouterr().err
    assert path.read_bytes() == before
    assert main(["keygen", str(path), "--force"]) == 0
    assert path.read_bytes() != before


def test_two_keys_differ(tmp_path):
    assert read_key_file(generate_key_file(tmp_path / "a")) != read_key_file(
        generate_key_file(tmp_path / "b")
    )


@pytest.mark.parametrize(
    ("content", "mode", "reason"),
    [
        ("ab" * KEY_BYTES, 0o644, "lets others read it"),
        ("ab" * 10, 0o600, "expected 64 hex digits"),
        ("zz" * KEY_BYTES, 0o600, "not hexadecimal"),
    ],
)
def test_bad_key_files_are_refused(tmp_path, content, mode, reason):
    path = tmp_path / "bad.key"
    path.write_text(content)
    os.chmod(path, mode)
    with pytest.raises(KeyFileError, match=reason):
        read_key_file(path)


def test_missing_key_file(tmp_path):
    with pytest.raises(KeyFileError, match="no such file"):
        read_key_file(tmp_path / "none")
