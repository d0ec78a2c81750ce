"""Per-frame label CSVs of an import (``pliss import --labels``): a key column (``file``,
``frame`` or ``t``), ``category`` and an optional ``room_id``; a Sequence's own
``labels.csv`` is one of them."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.sync import NearestMatcher
from pliss.io.text import csv_text
from pliss.validation import check_label_names

LABEL_KEYS = ("file", "frame", "t")


def read_label_csv(path: str | os.PathLike) -> tuple[str, dict[str, tuple[int | None, str]]]:
    """Read per-frame labels: a key column (``file``, ``frame`` or ``t``) and ``category``.

    An optional ``room_id`` column gives place identity (-1 outside every room; a
    ``transition`` row may name any room, as a Sequence's ``labels.csv`` writes doorways);
    without it every place of one category counts as one room (its index among the label
    names).

    Returns
    -------
    key_column : str
    labels : dict
        key (as written) -> ``(room_id or None, category)``.
    """
    path = Path(path)
    try:
        with csv_text(path) as handle:
            reader = csv.DictReader(handle)
            rows = [(reader.line_num, row) for row in reader]  # the file's own line numbers
            header = list(reader.fieldnames or [])
    except csv.Error as exc:
        raise PlissInputError(f"not a label CSV ({exc})", source=str(path)) from None
    keys = [k for k in LABEL_KEYS if k in header]
    if not rows or "category" not in header or len(keys) != 1:
        raise PlissInputError(
            f"expected a header with 'category' and exactly one of {LABEL_KEYS}, got "
            f"{list(header)}", source=str(path))
    labels, lines, rooms = {}, {}, {}
    for line, row in rows:
        if None in row or None in row.values():
            raise PlissInputError(f"line {line}: expected {len(header)} fields "
                                  f"({','.join(header)})", source=str(path))
        room = row.get("room_id")
        try:
            room_id = int(room) if room not in (None, "") else None
        except ValueError:
            room_id = -2
        if room_id is not None and room_id < -1:
            raise PlissInputError(f"line {line}, column 'room_id': expected an integer >= 0 "
                                  f"(-1 outside every room), got {room!r}", source=str(path))
        category = row["category"].strip()
        if not category:
            raise PlissInputError(f"line {line}, column 'category': expected a category, got "
                                  "an empty field", source=str(path))
        check_label_names([category], f"line {line}, column 'category'", source=str(path))
        # A doorway frame is `transition` in the room it is in (as a Sequence's labels.csv
        # writes it): it says nothing of that room's category.
        if room_id is not None and room_id >= 0 and category != "transition" \
                and rooms.setdefault(room_id, category) != category:
            raise PlissInputError(f"line {line}: room {room_id} is {category!r} here and "
                                  f"{rooms[room_id]!r} before; a room has one category",
                                  source=str(path))
        key = row[keys[0]].strip()
        if keys[0] == "t":
            try:
                finite = np.isfinite(float(key))
            except ValueError:
                finite = False
            if not finite:
                raise PlissInputError(f"line {line}, column 't': expected finite seconds, got "
                                      f"{key!r}", source=str(path))
            key = repr(float(key))  # 2.5 and 2.50 are one time
        if keys[0] == "frame":
            if not key.isdigit():
                raise PlissInputError(f"line {line}, column 'frame': expected a frame index, "
                                      f"got {key!r}", source=str(path))
            key = str(int(key))
        if key in labels and labels[key] != (room_id, category):
            raise PlissInputError(f"line {line}: {keys[0]} {key!r} is labeled otherwise on "
                                  f"line {lines[key]}", source=str(path))
        labels[key], lines[key] = (room_id, category), line
    return keys[0], labels


def frame_labels(path, label_table, keys: list[str], indices: list[int],
                  times: np.ndarray) -> tuple[np.ndarray, list[str], list, str | None]:
    """Each imported frame's label from ``label_table`` (:func:`read_label_csv`'s pair).

    Parameters
    ----------
    path : path-like
        The CSV (named in errors).
    label_table : (str, dict)
        Its key column and rows.
    keys : list of str
        Each frame's file name; ``indices`` its frame index, ``times`` ``(T,)`` its time in
        seconds (the key matched, whichever the column is).

    Returns
    -------
    room_ids : (T,) int
    categories : list of str
    names : list of str
        The sorted categories.
    note : str or None
        How many rows matched no frame, when some did not.
    """
    key_column, table = label_table
    if key_column == "frame":
        keys = [str(i) for i in indices]
    if key_column == "t":
        stamps, values = np.array([float(k) for k in table]), list(table.values())
        index = NearestMatcher(stamps, tolerance=1e-6)(times)
        lookup = [values[i] if i >= 0 else None for i in index]
    else:
        lookup = [table.get(k) for k in keys]
    used = (set(int(i) for i in index if i >= 0) if key_column == "t"
            else set(keys) & set(table))
    unused = len(table) - len(used)
    note = (f"{unused} of the {len(table)} label rows match no imported frame (frames left "
            f"out by --stride or as unsynced, or rows of frames not in the recording)"
            if unused else None)
    missing = [k if key_column != "t" else f"t={t:.6f}"
               for k, t, v in zip(keys, times, lookup, strict=True) if v is None]
    if missing:
        raise PlissInputError(f"no label for {len(missing)} frame(s), first {missing[:3]} "
                              f"(column {key_column!r})", source=str(path))
    names = sorted({category for _, category in lookup})
    room_ids = np.array([names.index(c) if r is None else r for r, c in lookup], dtype=int)
    return room_ids, [c for _, c in lookup], names, note
