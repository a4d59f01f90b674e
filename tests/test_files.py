"""exoctl.files: a file is replaced whole or not at all."""

import os
import stat

import pytest

from exoctl.files import TEMPORARY_SUFFIX, replaced_atomically


def test_a_finished_block_replaces_the_file_as_an_ordinary_readable_file(tmp_path):
    path = tmp_path / "a.json"
    path.write_text("old")
    umask = os.umask(0o022)
    try:
        with replaced_atomically(path) as tmp:
            assert (
                tmp.parent == tmp_path
                and tmp.name.startswith(".")
                and tmp.name.endswith(TEMPORARY_SUFFIX)
            )
            tmp.write_text("new")
            assert path.read_text() == "old"  # nothing visible before the block ends
    finally:
        os.umask(umask)
    assert path.read_text() == "new"
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


@pytest.mark.parametrize("interruption", [RuntimeError, KeyboardInterrupt])
def test_an_interrupted_block_keeps_the_old_file_and_leaves_no_temporary(tmp_path, interruption):
    path = tmp_path / "a.json"
    path.write_text("old")
    with pytest.raises(interruption):
        with replaced_atomically(path) as tmp:
            tmp.write_text('{"half": ')
            raise interruption()
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]
    assert list(tmp_path.glob("*.json")) == [path]
