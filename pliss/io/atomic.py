"""Writes that never leave a half-written file or folder behind.

Everything is written to a temporary sibling and renamed into place, so a crash or an
error leaves either the old content or the new, never a mixture.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from pliss.errors import PlissInputError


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
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{suffix}",
                                   dir=path.parent)
    except OSError as exc:  # named by the file asked for, not the temporary one
        raise PlissInputError(f"cannot write a file in its folder ({exc.strerror})",
                              source=str(path)) from None
    os.close(fd)
    tmp_path = Path(tmp)
    os.chmod(tmp_path, 0o666 & ~_umask())  # as open() would make it, not mkstemp's 0600
    try:
        yield tmp_path
        os.replace(tmp_path, path)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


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

    An existing folder at ``path`` is replaced only once the new one is complete, and only if
    it is empty or holds ``marker`` (an earlier output of the same kind, e.g.
    ``"sequence.json"``): anything else there is refused before any work is done.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path}: exists and overwrite=False")
    check_replaceable(path, marker)
    make_parent(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    os.chmod(tmp, 0o777 & ~_umask())  # as mkdir would make it, not mkdtemp's 0700
    try:
        yield tmp
        if path.exists():
            old = path.with_name(f".{path.name}.old-{os.getpid()}")
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")

