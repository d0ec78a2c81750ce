"""Atomic writes: a crash leaves old or new content, and no output replaces other data."""

from __future__ import annotations

import os
import stat

import pytest

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_directory, atomic_path, write_text


def test_a_folder_of_another_kind_is_refused_and_kept(tmp_path):
    other = tmp_path / "sequence"
    other.mkdir()
    (other / "sequence.json").write_text("{}")
    with pytest.raises(PlissInputError, match=r"holds no report\.json.*refusing to replace") as err:
        with atomic_directory(other, marker="report.json"):
            raise AssertionError("the work must not start")
    assert str(other) in str(err.value)
    assert [p.name for p in tmp_path.iterdir()] == ["sequence"]  # no temporary left
    assert (other / "sequence.json").read_text() == "{}"


def test_an_earlier_output_of_the_same_kind_or_an_empty_folder_is_replaced(tmp_path):
    earlier = tmp_path / "map"
    earlier.mkdir()
    (earlier / "report.json").write_text("old")
    (earlier / "stale.png").write_text("old")
    with atomic_directory(earlier, marker="report.json") as tmp:
        (tmp / "report.json").write_text("new")
    assert sorted(p.name for p in earlier.iterdir()) == ["report.json"]
    assert (earlier / "report.json").read_text() == "new"
    empty = tmp_path / "empty"
    empty.mkdir()
    with atomic_directory(empty, marker="report.json") as tmp:
        (tmp / "report.json").write_text("new")
    assert (empty / "report.json").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty", "map"]


def test_a_file_in_the_way_is_an_error_naming_it(tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("data")
    with pytest.raises(PlissInputError, match="not a folder"):
        with atomic_directory(blocker, marker="report.json"):
            pass
    with pytest.raises(PlissInputError, match="a file is in the way"):
        write_text(blocker / "out.txt", "x")
    with pytest.raises(PlissInputError, match="a file is in the way"):
        with atomic_directory(blocker / "out", marker="report.json"):
            pass
    with pytest.raises(PlissInputError, match="is a folder; expected the path of a file"):
        with atomic_path(tmp_path):
            pass
    assert blocker.read_text() == "data"


def test_outputs_take_the_umask_as_other_files_do(tmp_path):
    # Temporary files and folders are private (0600 / 0700); renamed into place they would
    # keep that, so other users could not read a result.
    previous = os.umask(0o027)
    try:
        with atomic_path(tmp_path / "out" / "a.txt") as tmp:
            tmp.write_text("x")
        with atomic_directory(tmp_path / "folder") as tmp:
            (tmp / "b.txt").write_text("y")
    finally:
        os.umask(previous)
    assert stat.S_IMODE((tmp_path / "out" / "a.txt").stat().st_mode) == 0o640
    assert stat.S_IMODE((tmp_path / "folder").stat().st_mode) == 0o750
