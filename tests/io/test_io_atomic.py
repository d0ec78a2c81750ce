"""Atomic writes: a crash leaves old or new content, and no output replaces other data."""

from __future__ import annotations

import errno
import os
import stat
import warnings
from pathlib import Path

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.atomic import _exchange, atomic_directory, atomic_path, write_text
from pliss.io.image_file import write_image_file

PROC_FDS = pytest.mark.skipif(not os.path.isdir("/proc/self/fd"),
                              reason="reads which file a descriptor names from /proc (Linux)")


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


def _no_space(*_args, **_kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_is_named_by_the_output_not_its_temporary(tmp_path, monkeypatch):
    for output, context in ((tmp_path / "map", atomic_directory),
                            (tmp_path / "labels.npz", atomic_path)):
        with pytest.raises(PlissInputError, match="could not be written: No space left") as err:
            with context(output):
                _no_space()
        assert str(err.value).startswith(f"{output}:") and ".tmp" not in str(err.value)
    # A frame the encoder made but the disk refused: named by the Sequence being written.
    monkeypatch.setattr(Path, "write_bytes", _no_space)
    with pytest.raises(PlissInputError, match=r"seq: could not be written: No space"):
        with atomic_directory(tmp_path / "seq") as tmp:
            write_image_file(tmp / "000000.png", np.zeros((4, 4, 3), np.uint8))
    # A file elsewhere the write needed is named beside the output.
    with pytest.raises(PlissInputError, match=r"out: could not be written: No space left on "
                       r"device \(writing /dev/shm/scratch\)"):
        with atomic_directory(tmp_path / "out"):
            raise OSError(errno.ENOSPC, "No space left on device", "/dev/shm/scratch")
    # Other errors are not a write's: they pass as they were.
    with pytest.raises(FileNotFoundError), atomic_path(tmp_path / "a.txt"):
        open(tmp_path / "missing.txt")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def replace_twice(folder):
    """Write a model folder in ``folder``, then replace it: the new one is there, alone."""
    out = folder / "model"
    for content in ("old", "new"):
        with atomic_directory(out, marker="model.json") as tmp:
            (tmp / "model.json").write_text(content)
    assert (out / "model.json").read_text() == "new"
    assert [p.name for p in folder.iterdir()] == ["model"]


@pytest.mark.parametrize("swaps", [True, False], ids=["exchange", "two-renames"])
def test_a_folder_is_replaced_leaving_nothing_beside_it(tmp_path, monkeypatch, swaps):
    import pliss.io.atomic as atomic

    swapped, exchange = [], atomic._exchange
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: swapped.append(
        exchange(a, b) if swaps else False) or swapped[-1])
    replace_twice(tmp_path)
    if swaps and not swapped[0]:
        pytest.skip("this file system does not swap names")
    assert swapped == [swaps]  # one replacement: swapped in one step, or in two renames


def test_an_exchange_swaps_the_two_folders(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "x").write_text("a")
    (b / "x").write_text("b")
    if not _exchange(a, b):
        pytest.skip("this file system does not swap names")
    assert ((a / "x").read_text(), (b / "x").read_text()) == ("b", "a")


def test_what_a_hard_kill_left_beside_an_output_is_reported(tmp_path):
    out = tmp_path / "home"
    (tmp_path / ".home.ab12cd34.tmp" / "frames").mkdir(parents=True)
    (tmp_path / ".home.ab12cd34.tmp" / "frames" / "000000.png").write_bytes(b"x" * 1000)
    (tmp_path / ".home.old-1234").mkdir()
    (tmp_path / ".home2.ab12cd34.tmp").mkdir()  # another output's
    (tmp_path / ".labels.ab12cd34.tmp.png").write_text("")  # labels.png's, not labels.npz's
    with pytest.warns(UserWarning, match=r"left 2 temporary copies beside it \(0\.0 MB; "
                      r"remove them\): .*\.home\.ab12cd34\.tmp, .*\.home\.old-1234$"):
        with atomic_directory(out) as tmp:
            (tmp / "sequence.json").write_text("{}")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        write_text(tmp_path / "labels.npz", "")
        with atomic_directory(tmp_path / "home3") as tmp:
            pass
    assert (tmp_path / ".home.ab12cd34.tmp").is_dir()  # reported, not removed


def _record_syncs(monkeypatch):
    """Log ``("sync", path)`` for each fsync and ``("rename", src, dst)`` for each rename."""
    import pliss.io.atomic as atomic

    log, fsync = [], os.fsync

    def logged_fsync(fd):
        log.append(("sync", os.path.realpath(f"/proc/self/fd/{fd}")))
        fsync(fd)

    def logged(rename):
        def logged_rename(src, dst):
            log.append(("rename", os.path.realpath(src), os.path.realpath(dst)))
            rename(src, dst)
        return logged_rename

    monkeypatch.setattr(os, "fsync", logged_fsync)
    monkeypatch.setattr(os, "replace", logged(os.replace))
    monkeypatch.setattr(os, "rename", logged(os.rename))
    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)  # renames the log sees
    return log


@PROC_FDS
def test_a_file_reaches_the_disk_before_its_rename_and_the_rename_after(tmp_path, monkeypatch):
    log = _record_syncs(monkeypatch)
    write_text(tmp_path / "a.txt", "new")
    sync_tmp, rename, sync_parent = log
    assert rename == ("rename", sync_tmp[1], str(tmp_path / "a.txt"))
    assert sync_parent == ("sync", str(tmp_path))


@PROC_FDS
@pytest.mark.parametrize("syncfs", [True, False], ids=["syncfs", "file-by-file"])
def test_a_folder_reaches_the_disk_whole_before_it_replaces_the_old(tmp_path, monkeypatch,
                                                                     syncfs):
    import pliss.io.atomic as atomic

    out = tmp_path / "model"
    for content in ("old", "new"):
        log = _record_syncs(monkeypatch)
        # Linux flushes the folder's file system in one call; elsewhere file by file.
        monkeypatch.setattr(atomic, "_syncfs", lambda root, log=log: syncfs and (
            log.append(("syncfs", os.path.realpath(root))) or True))
        with atomic_directory(out, marker="model.json") as tmp:
            (tmp / "model.json").write_text(content)
            (tmp / "frames").mkdir()
            (tmp / "frames" / "0.png").write_bytes(b"x")
            os.mkfifo(tmp / "frames" / "pipe")  # special files are not opened: it would block
            (tmp / "frames" / "link").symlink_to(tmp_path / "missing")
        flushed = 1 if syncfs else 4
        synced = {entry[1] for entry in log[:flushed]}
        assert synced == ({str(tmp)} if syncfs else {
            str(tmp / "model.json"), str(tmp / "frames" / "0.png"), str(tmp / "frames"),
            str(tmp)})
        assert all(entry[0] == "rename" for entry in log[flushed:-1])
        assert len(log) > flushed + 1
        assert log[-1] == ("sync", str(tmp_path))  # the renames themselves
    assert (out / "model.json").read_text() == "new"


def test_linux_flushes_a_folder_s_file_system_in_one_call(tmp_path):
    import ctypes

    import pliss.io.atomic as atomic

    (tmp_path / "x").write_text("x")
    assert atomic._syncfs(tmp_path) is hasattr(ctypes.CDLL(None), "syncfs")


def test_a_folder_is_replaced_by_renames_to_names_that_do_not_exist(tmp_path, monkeypatch):
    # Windows renames a folder only to a free name (and has no renameat2).
    import pliss.io.atomic as atomic

    rename = os.rename

    def windows_rename(src, dst):
        if os.path.exists(dst):
            raise PermissionError(errno.EACCES, "Access is denied", str(dst))
        rename(src, dst)

    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    monkeypatch.setattr(os, "rename", windows_rename)
    replace_twice(tmp_path)


@PROC_FDS
@pytest.mark.parametrize("code", [errno.EINVAL, errno.EOPNOTSUPP])
def test_a_file_system_that_cannot_flush_a_folder_still_takes_the_output(tmp_path,
                                                                         monkeypatch, code):
    # CIFS and some network shares refuse fsync of a folder; a file's flush still counts.
    fsync = os.fsync

    def share_fsync(fd):
        if os.path.isdir(os.path.realpath(f"/proc/self/fd/{fd}")):
            raise OSError(code, os.strerror(code))
        fsync(fd)

    monkeypatch.setattr(os, "fsync", share_fsync)
    write_text(tmp_path / "a.txt", "new")
    with atomic_directory(tmp_path / "out") as tmp:
        (tmp / "x").write_text("x")
    assert (tmp_path / "a.txt").read_text() == "new" and (tmp_path / "out" / "x").is_file()
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(
        OSError(errno.EIO, "Input/output error")))
    with pytest.raises(OSError, match="Input/output error"):
        write_text(tmp_path / "b.txt", "lost")  # a file's failed flush is an error
    assert not (tmp_path / "b.txt").exists()


def test_an_output_given_as_a_link_replaces_the_folder_it_names(tmp_path):
    target = tmp_path / "data" / "map"
    target.mkdir(parents=True)
    (target / "report.json").write_text("old")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "map").symlink_to(target)
    with atomic_directory(tmp_path / "out" / "map", marker="report.json") as tmp:
        (tmp / "report.json").write_text("new")
    assert (tmp_path / "out" / "map").is_symlink()  # the link stays, and names the new map
    assert (target / "report.json").read_text() == "new"
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["map"]
    assert [p.name for p in (tmp_path / "data").iterdir()] == ["map"]
    (target / "notes.txt").write_text("mine")
    (target / "report.json").unlink()
    with pytest.raises(PlissInputError, match="refusing to replace it"):
        with atomic_directory(tmp_path / "out" / "map", marker="report.json"):
            pass
    assert (target / "notes.txt").read_text() == "mine"


def test_a_new_folder_that_cannot_be_moved_in_leaves_the_old_one_in_place(tmp_path, monkeypatch):
    import pliss.io.atomic as atomic

    out = tmp_path / "model"
    with atomic_directory(out, marker="model.json") as tmp:
        (tmp / "model.json").write_text("old")
    rename = os.rename

    def refused(src, dst):  # Windows: a file of the new folder open elsewhere
        if str(dst) == str(out) and "old-" not in str(src):
            raise PermissionError(errno.EACCES, "Access is denied", str(src))
        rename(src, dst)

    monkeypatch.setattr(atomic, "_exchange", lambda a, b: False)
    monkeypatch.setattr(os, "rename", refused)
    with pytest.raises(PermissionError):
        with atomic_directory(out, marker="model.json") as tmp:
            (tmp / "model.json").write_text("new")
    assert (out / "model.json").read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["model"]
