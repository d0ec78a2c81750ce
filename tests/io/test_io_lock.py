"""One writer at a time: the lock of an output written in place."""

from __future__ import annotations

import signal

import pytest

from pliss.errors import PlissInputError
from pliss.io.lock import exclusive_writer


def test_a_second_writer_is_refused_naming_the_first(tmp_path, lock_holder):
    out = tmp_path / "run"
    child = lock_holder(out)
    try:
        with pytest.raises(PlissInputError, match=rf"run: another process \(pid {child.pid} on "
                                                  r".+\) is writing it"):
            with exclusive_writer(out):
                raise AssertionError("not reached")
    finally:
        child.communicate("")
    assert child.returncode == 0
    assert [p.name for p in tmp_path.iterdir()] == []  # the holder removed its lock file
    with exclusive_writer(out):  # free again
        assert (tmp_path / ".run.lock").is_file()
    assert not (tmp_path / ".run.lock").exists()


def test_a_hard_killed_writer_blocks_nobody(tmp_path, lock_holder):
    out = tmp_path / "run"
    child = lock_holder(out)
    child.send_signal(signal.SIGKILL)
    child.wait()
    assert (tmp_path / ".run.lock").exists()  # what the kill left; its lock went with it
    with exclusive_writer(out):
        pass
    assert not (tmp_path / ".run.lock").exists()


def test_the_lock_is_the_output_s_own(tmp_path, lock_holder):
    lock_holder(tmp_path / "run-a")
    with exclusive_writer(tmp_path / "run-b"):  # another output: free
        pass


@pytest.mark.parametrize("link", ["symbolic", "hard"])
def test_a_link_planted_as_the_lock_file_is_refused_and_its_target_kept(tmp_path, link):
    import os

    victim = tmp_path / "victim.txt"
    victim.write_text("IMPORTANT")
    (os.symlink if link == "symbolic" else os.link)(victim, tmp_path / ".run.lock")
    with pytest.raises(PlissInputError, match=r"run: its lock file .*\.run\.lock is a link"):
        with exclusive_writer(tmp_path / "run"):
            raise AssertionError("not reached")
    assert victim.read_text() == "IMPORTANT"


def test_a_file_system_without_locks_warns_and_writes(tmp_path, monkeypatch):
    import errno

    import pliss.io.lock as module

    def no_locks(fd):
        raise OSError(errno.ENOLCK, "No locks available")

    monkeypatch.setattr(module, "_lock", no_locks)
    with pytest.warns(UserWarning, match="takes no locks"):
        with pytest.raises(KeyError) as info, exclusive_writer(tmp_path / "run"):
            raise KeyError("the body's own error")
    assert info.value.__context__ is None  # not chained to the lock's
    assert list(tmp_path.iterdir()) == []


def test_one_folder_has_one_lock_however_it_is_named(tmp_path, monkeypatch, lock_holder):
    (tmp_path / "data" / "run").mkdir(parents=True)
    (tmp_path / "link").symlink_to(tmp_path / "data" / "run")
    lock_holder(tmp_path / "data" / "run")
    with pytest.raises(PlissInputError, match="another process"):
        with exclusive_writer(tmp_path / "link"):
            pass
    monkeypatch.chdir(tmp_path / "data" / "run")
    with pytest.raises(PlissInputError, match="another process"):
        with exclusive_writer("."):
            pass


def test_a_lock_taken_on_a_file_its_holder_just_removed_is_taken_again(tmp_path, monkeypatch):
    # The last holder removes the lock file as it lets go: a process that opened that file
    # just before locks a file no one else will open, and must open the new one.
    import os

    import pliss.io.lock as module

    opened, open_lock_file = [], module._open_lock_file

    def opening(lock_path, path):
        fd, writable = open_lock_file(lock_path, path)
        if not opened:  # the first file is removed and made again before its lock counts
            os.unlink(lock_path)
            os.close(open_lock_file(lock_path, path)[0])
        opened.append(os.fstat(fd).st_ino)
        return fd, writable

    monkeypatch.setattr(module, "_open_lock_file", opening)
    with exclusive_writer(tmp_path / "run"):
        assert len(opened) == 2 and os.stat(tmp_path / ".run.lock").st_ino == opened[-1]
    assert not (tmp_path / ".run.lock").exists()
