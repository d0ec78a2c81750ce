"""Read a numeric series from CSV or NumPy files, with errors that name the row and column."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.npz import load_npz
from pliss.io.text import csv_text


def read_series(path: str | os.PathLike) -> np.ndarray:
    """Read a series as a ``(T, D)`` float array.

    Parameters
    ----------
    path : path-like
        ``.csv`` (one column per dimension; a header row of names is optional), ``.npy``
        (array of shape ``(T,)`` or ``(T, D)``) or ``.npz`` (array ``data``).

    Raises
    ------
    PlissInputError
        Empty file, ragged rows, a non-numeric cell, NaN or infinity, wrong dimensionality.
    """
    path = Path(path)
    if path.is_dir():
        raise PlissInputError("is a folder; expected a series file (.csv, .npy or .npz)",
                              source=str(path))
    if not path.is_file():
        raise PlissInputError("no such file", source=str(path))
    suffix = path.suffix.lower()
    if suffix == ".npy":
        data = _load_npy(path)
    elif suffix == ".npz":
        data = load_npz(path, ("data",), content="a series")["data"]
    else:
        data = _read_csv(path)
    if data.dtype.kind not in "biuf":
        raise PlissInputError(f"expected numbers, got dtype {data.dtype}", source=str(path))
    if data.ndim == 1:
        data = data[:, None]
    if data.ndim != 2:
        raise PlissInputError(f"expected shape (T,) or (T, D), got {data.shape}", source=str(path))
    if data.shape[0] == 0 or data.shape[1] == 0:
        raise PlissInputError("the series is empty", source=str(path))
    data = data.astype(float)
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise PlissInputError(
            f"sample {row}, column {col}: expected a finite number, got {data[row, col]}",
            source=str(path))
    return data


def _load_npy(path: Path) -> np.ndarray:
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise PlissInputError(f"cannot read as .npy ({exc})", source=str(path)) from None


def _read_csv(path: Path) -> np.ndarray:
    try:
        with csv_text(path) as handle:
            reader = csv.reader(handle)  # (file line, row): messages name the file's line
            rows = [(reader.line_num, row) for row in reader
                    if row and any(c.strip() for c in row)]
    except csv.Error as exc:
        raise PlissInputError(f"cannot read as CSV ({exc})", source=str(path)) from None
    if not rows:
        raise PlissInputError("the file is empty", source=str(path))
    start = 0
    try:
        [float(c) for c in rows[0][1]]
    except ValueError:
        start = 1  # a header row
    width = len(rows[0][1])
    values = []
    for k, row in rows[start:]:
        if len(row) != width:
            raise PlissInputError(f"line {k}: expected {width} columns, got {len(row)}",
                                  source=str(path))
        try:
            values.append([float(c) for c in row])
        except ValueError:
            bad = next(c for c in row if not _is_number(c))
            raise PlissInputError(f"line {k}: expected a number, got {bad!r}",
                                  source=str(path)) from None
        finite = np.isfinite(values[-1])
        if not finite.all():
            column = int(np.flatnonzero(~finite)[0])
            raise PlissInputError(f"line {k}, column {column}: expected a finite number, got "
                                  f"{row[column].strip()}", source=str(path))
    if not values:
        raise PlissInputError("the file has a header but no data rows", source=str(path))
    return np.array(values)


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True
