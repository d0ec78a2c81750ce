"""The one reader of the text files PLISS and simworld take (JSON, YAML, CSV, logs), and the
writer of the free-form provenance (``meta``) they carry.

A file that cannot be read, or whose bytes are not UTF-8 (an image or an archive given where
a CSV belongs, a truncated download), is a :class:`pliss.errors.PlissInputError` naming the
file and where its first bad byte lies, not a ``UnicodeDecodeError`` traceback.
"""

from __future__ import annotations

import io
import json
import os
import reprlib
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError

JSON_ERRORS = (ValueError, RecursionError)
"""What ``json.loads`` raises on a bad document: a syntax error (``JSONDecodeError``, a
``ValueError``), an integer of more than 4,300 digits, or nesting deeper than the stack."""


_BRIEF = reprlib.Repr()  # attributes, not arguments, before Python 3.12
_BRIEF.maxlevel, _BRIEF.maxtuple, _BRIEF.maxlist, _BRIEF.maxdict = 2, 4, 4, 4
_BRIEF.maxstring, _BRIEF.maxother, _BRIEF.maxlong = 60, 60, 40


def brief(value) -> str:
    """A short ``repr`` of a value read from a file, for a message: a few YAML aliases make a
    file of a few hundred bytes a structure of billions of items, whose full ``repr`` would
    exhaust the memory."""
    return _BRIEF.repr(value)


_MARKDOWN = str.maketrans({c: "\\" + c for c in "\\|`[]<>*"})


def markdown_text(text) -> str:
    """``text`` (a label name from a file) escaped for a Markdown report: no table cell it
    breaks, no link, image, HTML or code it opens."""
    return str(text).translate(_MARKDOWN)


def read_text(path: str | os.PathLike) -> str:
    """The UTF-8 text of ``path`` (without a byte-order mark, which spreadsheets write); raises
    naming the file when it is missing, unreadable or not UTF-8."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8-sig")  # a leading byte-order mark is dropped
    except UnicodeDecodeError as exc:
        raise PlissInputError(f"not UTF-8 text: byte 0x{exc.object[exc.start]:02x} at offset "
                              f"{exc.start} (a binary file?)", source=str(path)) from None
    except OSError as exc:
        raise PlissInputError(f"cannot read ({exc.strerror or exc})", source=str(path)) from None


def csv_text(path: str | os.PathLike) -> io.StringIO:
    """:func:`read_text` as a stream for :mod:`csv` (newlines kept as the file has them)."""
    return io.StringIO(read_text(path), newline="")


def yaml_problem(exc: Exception) -> str:
    """One line saying where and why PyYAML refused a file (its own messages run to several
    lines, quoting the text)."""
    mark = getattr(exc, "problem_mark", None)
    where = f"at line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
    problem = getattr(exc, "problem", None)
    if problem is None and hasattr(exc, "character"):  # a ReaderError: a byte YAML refuses
        character = exc.character
        code = character if isinstance(character, int) else ord(character[:1] or "\0")
        problem = f"character #x{code:04x} at offset {exc.position} is not allowed"
    return where + " ".join(str(problem if problem is not None else exc).split())


def meta_json(meta: dict, **options) -> str:
    """``meta`` (free-form provenance) as JSON, NumPy scalars and arrays as their values and
    paths as text; anything else JSON cannot hold is an error naming it."""

    def plain(value):
        if isinstance(value, np.generic | np.ndarray):
            return value.tolist()
        if isinstance(value, os.PathLike):
            return os.fspath(value)
        raise PlissInputError(f"meta: expected JSON values (numbers, text, lists, objects), "
                              f"got {type(value).__name__} {value!r}")

    return json.dumps(meta, default=plain, **options)
