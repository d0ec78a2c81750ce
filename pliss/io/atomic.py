"""Writes that never leave a half-written file or folder behind.

Everything is written to a temporary sibling, flushed to the disk (``fsync``) and renamed
into place, and the rename flushed too, so a crash, an error or a power cut leaves either
the old content or the new, never a mixture nor an empty file (on macOS ``fsync`` reaches
the drive, not its own cache: a power cut there may still lose the newest writes). A folder
replacing an earlier one is swapped with it in one step where the system can (Linux's
``renameat2``), so even a hard kill leaves the output path holding one of the two. What a
hard kill leaves of a temporary sibling (``.NAME.XXXXXXXX.tmp``) is reported when that
output is next written.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import os
import re
import shutil
import stat
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path

from pliss.errors import PlissInputError

WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS)
"""Errors that can only come from writing: named by the output being written."""

_LEFTOVER = re.compile(r"\..+\.[a-z0-9_]{8}\.tmp(?:\.\w+)?")
"""A temporary file of this module's writers (``tempfile``'s eight random characters)."""


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success.

    Parameters
    ----------
    path : path-like
        The final file.
    suffix : str, optional
        Suffix of the temporary file (some writers pick the format from it); defaults to
        the final file's suffix.
    """
    path = check_output_file(path)
    make_parent(path)
    suffix = path.suffix if suffix is None else suffix
    warn_leftovers(path, prefix=path.stem, suffix=suffix)
    fd, tmp_path = _temporary_file(path, suffix)
    os.close(fd)
    try:
        with naming_write_errors(path):
            yield tmp_path
            sync_file(tmp_path)
            os.replace(tmp_path, path)
            sync_folder(path.parent)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


@contextlib.contextmanager
def naming_write_errors(path: str | os.PathLike) -> Iterator[None]:
    """Turn an error only a write can give (a full disk, a quota, a read-only system) into
    one naming ``path``, the output being written, rather than a temporary file or none."""
    try:
        yield
    except OSError as exc:
        if exc.errno not in WRITE_ERRNOS:
            raise
        # A file elsewhere (not the output, nor its temporary copy or what is in it) is
        # named too.
        ours = (str(path), str(Path(path).parent / f".{Path(path).name}."))
        other = exc.filename is not None and not str(exc.filename).startswith(ours)
        where = f" (writing {exc.filename})" if other else ""
        raise PlissInputError(f"could not be written: {exc.strerror or exc}{where}",
                              source=str(path)) from exc


def warn_leftovers(path: Path, *, prefix: str, suffix: str = "") -> list[Path]:
    """Warn of what interrupted writes of ``path`` left beside it (a hard kill runs no
    clean-up): its temporary siblings ``.PREFIX.XXXXXXXX.tmpSUFFIX``, and ``.PREFIX.old-*``
    of a folder being replaced.

    Returns
    -------
    list of Path
        The leftovers found (not removed: another process may be writing ``path`` now).
    """
    if not path.parent.is_dir():
        return []
    pattern = re.compile(re.escape(f".{prefix}.") + r"(?:[a-z0-9_]{8}" + re.escape(
        f".tmp{suffix}") + r"|old-\w+)")
    found = sorted(p for p in path.parent.iterdir() if pattern.fullmatch(p.name))
    if found:
        size = sum(_size(p) for p in found)
        warnings.warn(f"{path}: an interrupted write left {len(found)} temporary "
                      f"{'copy' if len(found) == 1 else 'copies'} beside it "
                      f"({size / 1e6:.1f} MB; remove them): "
                      + ", ".join(str(p) for p in found), stacklevel=4)
    return found


def _size(path: Path) -> int:
    try:  # another process may be renaming or removing it now
        if path.is_file():
            return path.stat().st_size
        return sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
    except FileNotFoundError:
        return 0


def remove_leftovers(folder: str | os.PathLike) -> None:
    """Remove the temporary files interrupted writes left inside ``folder``, an output
    folder this toolkit owns whole (a RUN's ``.frames.XXXXXXXX.tmp.jsonl``)."""
    for entry in Path(folder).iterdir():
        if _LEFTOVER.fullmatch(entry.name) and entry.is_file():
            entry.unlink(missing_ok=True)


def open_temporary(path: Path, *, suffix: str | None = None):
    """A text file ``.STEM.XXXXXXXX.tmp[.suffix]`` beside ``path``, open for writing (UTF-8),
    with the permissions ``open()`` would give ``path``; returns ``(handle, temporary path)``."""
    fd, tmp = _temporary_file(path, path.suffix if suffix is None else suffix)
    return os.fdopen(fd, "w", encoding="utf-8"), tmp


def _temporary_file(path: Path, suffix: str) -> tuple[int, Path]:
    """``(descriptor, path)`` of a new ``.STEM.XXXXXXXX.tmpSUFFIX`` beside ``path``, with the
    permissions ``open()`` would give it (not ``mkstemp``'s 0600)."""
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{suffix}",
                                   dir=path.parent)
    except OSError as exc:  # named by the file asked for, not the temporary one
        raise PlissInputError(f"cannot write a file in its folder ({exc.strerror})",
                              source=str(path)) from None
    os.chmod(tmp, 0o666 & ~_umask())
    return fd, Path(tmp)


def _umask() -> int:
    """The process's file-creation mask (read by setting it, then set back)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def make_parent(path: Path) -> None:
    """Create the folder ``path`` goes in; a file in the way is an error naming it."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise PlissInputError("cannot create its folder: a file is in the way",
                              source=str(path)) from None


def check_output_file(path: str | os.PathLike, *, suffix: str | None = None) -> Path:
    """Refuse, before any work, an output file path that cannot be written: a folder, one
    whose folder cannot be made because a file is in the way or takes no new file, or (given
    ``suffix``, e.g. ``".png"``) one whose name says another format than the one written."""
    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix:
        raise PlissInputError(f"expected a file name ending {suffix} (a {suffix[1:].upper()} "
                              f"file is written), got {path.suffix or 'none'!r}",
                              source=str(path))
    if path.is_dir():
        raise PlissInputError("is a folder; expected the path of a file to write",
                              source=str(path))
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise PlissInputError("cannot create its folder: a file is in the way",
                                      source=str(path))
            break
    # A file can be made in its folder, or in the nearest folder that exists, where its own
    # would be made (permissions, a read-only system).
    existing = next(p for p in (path.parent, *path.parent.parents) if p.exists() or p == p.parent)
    try:
        fd, probe = tempfile.mkstemp(prefix=".pliss-probe.", suffix=".tmp", dir=existing)
    except OSError as exc:
        raise PlissInputError(f"cannot write a file in its folder ({exc.strerror})",
                              source=str(path)) from None
    os.close(fd)
    os.unlink(probe)
    return path


BINARY_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".gif", ".pdf",
                   ".npz", ".npy", ".h5", ".bag", ".mcap")
"""Suffixes of formats that are not text, refused for a text output (a CSV or JSON file)."""


def check_output_option(value: str | None, option: str, *, refused: tuple[str, ...] = (),
                        writes: str = "text", hint: str = "") -> None:
    """Refuse, before any work, an output option (``--output``) given as ``''``, or naming a
    file whose suffix is one of ``refused`` (the command ``writes`` another format), or one
    :func:`check_output_file` refuses; ``None`` (not given) passes."""
    if value is None:
        return
    if value == "":
        raise PlissInputError(f"{option}: expected a path, got ''")
    if Path(value).suffix.lower() in refused:
        raise PlissInputError(f"{option}: writes {writes}, not {Path(value).suffix!r}"
                              + (f" ({hint})" if hint else ""), source=value)
    check_output_file(value)


def check_replaceable(path: Path, marker: str | None) -> None:
    """Refuse an output folder ``path`` that exists and is neither empty nor holds ``marker``
    (the file every output of its kind has), so a mistyped output never deletes other data."""
    if not path.exists():
        return
    if not path.is_dir():
        raise PlissInputError("exists and is not a folder; refusing to replace it",
                              source=str(path))
    if any(path.iterdir()) and not (marker is not None and (path / marker).is_file()):
        kind = f"holds no {marker}" if marker else "is not empty"
        raise PlissInputError(
            f"a folder that {kind} is already there, so it is not an earlier output of this "
            "kind; refusing to replace it (choose another output folder or remove it)",
            source=str(path))


@contextlib.contextmanager
def atomic_directory(path: str | os.PathLike, *, marker: str | None = None,
                     overwrite: bool = True) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; move it onto ``path`` on success.

    An existing folder at ``path`` (or, where ``path`` is a symbolic link, at the folder it
    names) is replaced only once the new one is complete, and only if it is empty or holds
    ``marker`` (an earlier output of the same kind, e.g. ``"sequence.json"``): anything else
    there is refused before any work is done.
    """
    path = Path(path)
    if path.is_symlink():  # the folder it names is the one replaced, not the link
        path = Path(os.path.realpath(path))
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists and overwrite=False")
    check_replaceable(path, marker)
    make_parent(path)
    warn_leftovers(path, prefix=path.name)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    except OSError as exc:  # named by the folder asked for, not the temporary one
        raise PlissInputError(f"cannot write a folder beside it ({exc.strerror})",
                              source=str(path)) from None
    os.chmod(tmp, 0o777 & ~_umask())  # as mkdir would make it, not mkdtemp's 0700
    try:
        with naming_write_errors(path):
            yield tmp
            sync_tree(tmp)
            if path.exists():
                replace_folder(tmp, path)  # the old folder is now at tmp, removed below
            else:
                os.replace(tmp, path)
            sync_folder(path.parent)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def sync_file(path: str | os.PathLike) -> None:
    """Flush a written file's content to the disk (``fsync``), so a rename of it that
    survives a power cut never names an empty or partial file."""
    # Windows flushes only a handle open for writing.
    _fsync(path, os.O_RDONLY if os.name == "posix" else os.O_RDWR)


def _fsync(path: str | os.PathLike, flags: int) -> None:
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


UNSYNCED_FOLDER_ERRNOS = frozenset((errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EBADF))
"""What ``fsync`` of a folder returns where the file system cannot flush one (CIFS and some
network shares): the renames are made, their flush is the server's."""


def sync_folder(path: str | os.PathLike) -> None:
    """Flush a folder's entries (the renames into it) to the disk; a no-op where folders
    cannot be opened (Windows, whose renames are written through) or flushed (CIFS)."""
    if os.name != "posix":
        return
    try:
        _fsync(path, os.O_RDONLY)
    except OSError as exc:
        if exc.errno not in UNSYNCED_FOLDER_ERRNOS:
            raise


def sync_tree(root: str | os.PathLike) -> None:
    """Flush every file and folder under ``root`` (a folder about to be renamed into place):
    on Linux by one ``syncfs`` of its file system (a Sequence of 2,000 frames in 0.13 s
    against 0.66 s file by file), elsewhere file by file (links and other special files
    skipped: a FIFO would block)."""
    if _syncfs(root):
        return
    for folder, _, files in os.walk(root):
        for name in files:
            path = os.path.join(folder, name)
            if stat.S_ISREG(os.lstat(path).st_mode):
                sync_file(path)
        sync_folder(folder)


def _syncfs(root: str | os.PathLike) -> bool:
    """Flush the file system holding ``root`` (Linux ``syncfs``); False where there is none."""
    syncfs = _libc("syncfs")
    if syncfs is None:  # not Linux
        return False
    fd = os.open(root, os.O_RDONLY)
    try:
        if syncfs(fd) != 0:
            code = ctypes.get_errno()
            raise OSError(code, os.strerror(code), str(root))
    finally:
        os.close(fd)
    return True


def replace_folder(new: Path, path: Path) -> None:
    """Put folder ``new`` at ``path`` and the folder that was there at ``new``: in one step
    where the system swaps names (Linux ``renameat2(RENAME_EXCHANGE)``), else in two renames
    through a uniquely named ``.NAME.old-XXXXXXXX``."""
    if _exchange(new, path):
        return
    # A name no other process holds: made, then freed, since Windows renames a folder only
    # to a name that does not exist.
    old = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-", dir=path.parent))
    old.rmdir()
    os.rename(path, old)
    try:
        os.rename(new, path)
    except BaseException:  # (Windows: a file of it open elsewhere) the old output goes back
        os.rename(old, path)
        raise
    os.rename(old, new)


def _libc(name: str):
    """The C library's function ``name`` (errno kept), or None where there is none."""
    try:
        return getattr(ctypes.CDLL(None, use_errno=True), name)
    except (AttributeError, OSError, TypeError):  # not in this libc, or no libc (Windows)
        return None


_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _exchange(a: Path, b: Path) -> bool:
    """Swap ``a`` and ``b`` atomically; False where the system or file system cannot."""
    renameat2 = _libc("renameat2")
    if renameat2 is None:  # not glibc 2.28+, not Linux (Windows)
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    if renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP, errno.ENOTSUP):
        return False
    raise OSError(code, os.strerror(code), str(b))


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")

