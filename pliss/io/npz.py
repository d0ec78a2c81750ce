"""The toolkit's ``.npz`` files: written atomically, read with errors that name the file.

Every array file the toolkit reads (place models, codebooks, histograms, a Sequence's
scans and label grid, a RUN's posterior, a map folder's labels) comes back through
:func:`load_npz`, so a missing, truncated or foreign file is one clear
:class:`~pliss.errors.PlissInputError` wherever it is read. Files written on their own go
through :func:`save_npz`; those of a folder written whole (a Sequence, a map) are saved
into its temporary folder, which is renamed into place (:mod:`pliss.io.atomic`).
"""

from __future__ import annotations

import os
import zipfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_path

# Every .npz is a zip archive: a local file header, or the end record of an empty one.
_ZIP_SIGNATURES = (b"PK\x03\x04", b"PK\x05\x06")


def save_npz(path: str | os.PathLike, **arrays: np.ndarray) -> None:
    """Save arrays to a compressed ``.npz`` atomically (no pickled objects)."""
    with atomic_path(path, suffix=".npz") as tmp:
        np.savez_compressed(tmp, **arrays)


def load_npz(path: str | os.PathLike, required: Iterable[str] = (), *,
             content: str = ".npz") -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` at ``path``, read whole.

    Parameters
    ----------
    path : path-like
        The file.
    required : iterable of str
        Arrays the file must hold.
    content : str
        What the file should be, for the messages (``"place models"``).

    Returns
    -------
    dict of str to ndarray
        The arrays by name; no pickled objects are read.

    Raises
    ------
    PlissInputError
        Naming the file: it is missing, a folder, not a zip archive (a ``.npy``, an image,
        text), truncated, holds pickled objects or an array larger than the memory, or lacks
        a ``required`` array.
    """
    path = Path(path)
    source = str(path)
    if path.is_dir():
        raise PlissInputError(f"expected a file of {content}, found a folder", source=source)
    try:
        with path.open("rb") as stream:
            head = stream.read(4)
    except FileNotFoundError:
        raise PlissInputError(f"no such file (expected {content})", source=source) from None
    except OSError as exc:
        raise PlissInputError(f"cannot read {content} ({exc.strerror})", source=source) from None
    if head not in _ZIP_SIGNATURES:
        raise PlissInputError(
            f"cannot read {content}: not a .npz archive (it begins {head!r}, a .npz begins "
            f"b'PK\\x03\\x04')", source=source)
    try:
        # The stream is ours to close: np.load left a truncated archive's file open.
        with path.open("rb") as stream, np.load(stream, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise PlissInputError(f"cannot read {content} ({exc})", source=source) from None
    except MemoryError as exc:  # a few kilobytes can declare terabytes
        raise PlissInputError(f"cannot read {content}: an array in it is larger than this "
                              f"machine's memory ({exc})", source=source) from None
    missing = [key for key in required if key not in arrays]
    if missing:
        raise PlissInputError(
            f"cannot read {content}: expected arrays {missing}, it has {sorted(arrays)}",
            source=source)
    return arrays
