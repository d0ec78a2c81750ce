"""One writer at a time for an output written in place (a RUN).

A RUN is written as the run goes, so two processes writing one would mix their frames and
``run.json`` without either failing. :func:`exclusive_writer` holds a lock on a hidden file
beside the output, ``.NAME.lock`` (beside, so it outlives the folder swap of
``--overwrite``), for as long as the output is written. The system releases the lock when
its process ends, however it ends, so a hard-killed run never blocks the next one; the file
itself is removed by the holder when it is done (on Windows, which removes no open file, it
stays).
"""

from __future__ import annotations

import contextlib
import errno
import os
import socket
import stat
import warnings
from collections.abc import Iterator
from pathlib import Path

from pliss.errors import PlissInputError
from pliss.io.atomic import make_parent

_BUSY = (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK, errno.EDEADLK)
"""What a lock taken by another process answers (Windows: EACCES or EDEADLK)."""


LOCK_OFFSET = 1 << 20
"""Where Windows locks its byte: past the holder's text, which its byte lock would keep other
processes from reading."""


@contextlib.contextmanager
def exclusive_writer(path: str | os.PathLike) -> Iterator[None]:
    """Hold the lock of output ``path`` while the block writes it.

    Raises
    ------
    PlissInputError
        If another process holds it, naming that process (its pid and host).
    """
    path = Path(os.path.abspath(path))
    if path.is_symlink():  # one lock for the folder, however it is named
        path = Path(os.path.realpath(path))
    make_parent(path)
    lock_path = path.parent / f".{path.name}.lock"
    fd = None
    while fd is None:
        fd, writable = _open_lock_file(lock_path, path)
        try:
            _lock(fd)
        except OSError as exc:
            os.close(fd)
            if exc.errno in _BUSY:
                raise PlissInputError(
                    f"another process ({_holder(lock_path)}) is writing it; wait for it to "
                    "end, or write another output", source=str(path)) from None
            warnings.warn(f"{path}: this file system takes no locks ({exc.strerror}); run "
                          "one writer of it at a time", stacklevel=3)
            fd = -1
            break
        # The last holder removes the file as it lets go: a lock on a removed file is none.
        try:
            current = os.lstat(lock_path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            current = False
        if not current:
            _unlock(fd)
            os.close(fd)
            fd = None
    try:
        if fd >= 0 and writable:  # another user's file left by a hard kill: locked, unsigned
            os.ftruncate(fd, 0)
            os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}".encode())
        yield
    finally:
        with contextlib.suppress(OSError):  # Windows removes no open file: it stays
            os.unlink(lock_path)
        if fd >= 0:
            _unlock(fd)
            os.close(fd)


def _open_lock_file(lock_path: Path, path: Path) -> tuple[int, bool]:
    """Open (or create) the lock file itself, never what a link there names: a symbolic or
    hard link planted in its place (a shared folder, an unpacked archive) would have its
    target truncated. Returns the descriptor and whether it is open for writing (another
    user's file, which a lock needs only to read)."""
    nofollow = getattr(os, "O_NOFOLLOW", 0)
    fd, writable = None, True
    try:
        fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | nofollow, 0o666)
    except PermissionError:
        fd, writable = os.open(lock_path, os.O_RDONLY | nofollow), False
    except OSError as exc:
        if exc.errno != errno.ELOOP and not lock_path.is_symlink():
            raise
    if fd is not None:
        info = os.fstat(fd)
        if stat.S_ISREG(info.st_mode) and info.st_nlink == 1 and not lock_path.is_symlink():
            return fd, writable
        os.close(fd)
    raise PlissInputError(f"its lock file {lock_path} is a link or not a plain file; "
                          "refusing to write through it (remove it if it is yours)",
                          source=str(path))


def _lock(fd: int) -> None:
    """Take the lock without waiting; an ``OSError`` if another process holds it."""
    if os.name == "nt":
        import msvcrt

        os.lseek(fd, LOCK_OFFSET, os.SEEK_SET)
        msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        return
    import fcntl

    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)


def _unlock(fd: int) -> None:
    if os.name == "nt":
        import msvcrt

        os.lseek(fd, LOCK_OFFSET, os.SEEK_SET)
        with contextlib.suppress(OSError):
            msvcrt.locking(fd, msvcrt.LK_UNLCK, 1)
        return
    import fcntl

    fcntl.flock(fd, fcntl.LOCK_UN)


def _holder(lock_path: Path) -> str:
    """Who holds the lock, as it wrote itself in (``pid N on HOST``)."""
    try:
        text = lock_path.read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        text = ""
    return text or "a process"
