"""The text parts of a Sequence, checked: per-frame CSV rows and ``sequence.json`` fields.

Each reader names the file, the line or field, what was expected and what it found; a frame's
PNG header gives its size without decoding it.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.text import csv_text
from pliss.validation import check_label_names


def png_size(path: Path) -> tuple[int, int] | None:
    """``(H, W)`` from the PNG header of the image at ``path``; None when it is not one."""
    try:
        with path.open("rb") as handle:
            head = handle.read(24)
    except OSError:
        return None
    if len(head) < 24 or head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return int.from_bytes(head[20:24], "big"), int.from_bytes(head[16:20], "big")


def read_frame_rows(path: Path, columns: tuple[str, ...]) -> list[dict[str, str]]:
    """Rows of a per-frame CSV with ``columns`` (the first is ``frame``, 0, 1, ... in order)."""
    try:
        with csv_text(path) as handle:
            reader = csv.DictReader(handle)
            missing = [c for c in columns if c not in (reader.fieldnames or [])]
            if missing:
                raise PlissInputError(
                    f"missing column(s) {missing}; expected header {','.join(columns)}, got "
                    f"{reader.fieldnames}",
                    source=str(path),
                )
            rows = list(reader)
    except csv.Error as exc:  # a NUL byte, a field past the csv module's limit
        raise PlissInputError(f"not a CSV file ({exc})", source=str(path)) from None
    for k, row in enumerate(rows):  # row k is frame k: a reordered or gapped file is refused
        if row_number(row, "frame", path, k + 2, int) != k:
            raise PlissInputError(f"line {k + 2}, column 'frame': expected frame {k} (one row "
                                  f"per frame, in order), got {row['frame']!r}", source=str(path))
    return rows


def row_number(row: dict[str, str], key: str, path: Path, line: int, kind=float):
    """``row[key]`` as ``kind``; an error naming ``path``, ``line`` and the column otherwise."""
    try:
        return kind(row[key])
    except (TypeError, ValueError):
        raise PlissInputError(
            f"line {line}, column {key!r}: expected {'an integer' if kind is int else 'a number'}"
            f", got {row[key]!r}",
            source=str(path),
        ) from None


def is_number(value) -> bool:
    """Whether a parsed JSON or YAML ``value`` is a finite number (``true`` is not one)."""
    return (isinstance(value, (int, float)) and not isinstance(value, bool)
            and bool(np.isfinite(value)))


def json_field(meta: dict, key: str, kind, path: Path, default=None, block: str = ""):
    """``meta[key]`` as ``kind`` (``int`` or ``float``); a missing required field or a value
    that is not a finite number of that kind is an error naming the field (inside ``block``,
    e.g. ``laser.n_beams``)."""
    name = f"{block}.{key}" if block else key
    if key not in meta:
        if default is None:
            raise PlissInputError(f"missing field {name!r}", source=str(path))
        return default
    value = meta[key]
    if not is_number(value) or (kind is int and value != int(value)):
        expected = "an integer" if kind is int else "a finite number"
        raise PlissInputError(f"field {name!r}: expected {expected}, got {value!r}",
                              source=str(path))
    return kind(value)


def room_of_feature(feature, k: int, path: Path) -> dict:
    """One GeoJSON feature of ``rooms.geojson`` as a room: its properties (``id`` an integer,
    ``category`` a name, ``enterable`` a boolean when given), ``polygon`` ``(N, 2)`` and
    ``holes``, each ring of at least three finite vertices (the closing one dropped)."""
    where = f"feature {k}"
    props = feature.get("properties") if isinstance(feature, dict) else None
    if not isinstance(props, dict) or "id" not in props or "category" not in props:
        raise PlissInputError(f"{where}: expected properties id and category", source=str(path))
    if isinstance(props["id"], bool) or not isinstance(props["id"], int):
        raise PlissInputError(f"{where}: property 'id': expected an integer, got "
                              f"{props['id']!r}", source=str(path))
    if not isinstance(props["category"], str) or not props["category"]:
        raise PlissInputError(f"{where}: property 'category': expected a name, got "
                              f"{props['category']!r}", source=str(path))
    check_label_names([props["category"]], f"{where}: property 'category'", source=str(path))
    if not isinstance(props.get("enterable", True), bool):
        raise PlissInputError(f"{where}: property 'enterable': expected true or false, got "
                              f"{props['enterable']!r}", source=str(path))
    geometry = feature.get("geometry")
    rings = geometry.get("coordinates") if isinstance(geometry, dict) else None
    if not isinstance(rings, list) or not rings:
        raise PlissInputError(f"{where}: expected a Polygon geometry's coordinates (a list of "
                              "rings)", source=str(path))
    parsed = []
    for r, ring in enumerate(rings):
        try:
            vertices = np.asarray(ring, dtype=float)
        except (TypeError, ValueError):
            vertices = np.zeros((0,))
        if vertices.ndim != 2 or vertices.shape[1] != 2 or len(vertices) < 4:
            raise PlissInputError(f"{where}, ring {r}: expected at least 4 [x, y] vertices (a "
                                  "closed ring of three or more)", source=str(path))
        if not np.isfinite(vertices).all():
            raise PlissInputError(f"{where}, ring {r}: expected finite coordinates (metres)",
                                  source=str(path))
        if not np.array_equal(vertices[0], vertices[-1]):  # GeoJSON's rings close
            raise PlissInputError(f"{where}, ring {r}: expected a closed ring (its last vertex "
                                  f"its first), got {vertices[0].tolist()} .. "
                                  f"{vertices[-1].tolist()}", source=str(path))
        parsed.append(vertices[:-1])
    return {**props, "polygon": parsed[0], "holes": parsed[1:]}
