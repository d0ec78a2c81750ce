"""One place for argument checks at the public boundary.

Every message names the argument, what was expected and what arrived.
"""

from __future__ import annotations

import os
import unicodedata
from collections import Counter
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from pliss.errors import PlissInputError


def _describe(value: Any) -> str:
    if isinstance(value, np.ndarray):
        return f"array of shape {value.shape} and dtype {value.dtype}"
    return f"{type(value).__name__} {value!r}"


def check_array(
    value: Any,
    name: str,
    *,
    ndim: int | tuple[int, ...] | None = None,
    dtype: type | np.dtype | None = float,
    finite: bool = True,
    nonnegative: bool = False,
    integral: bool = False,
    min_rows: int = 0,
    source: str | None = None,
) -> np.ndarray:
    """Convert ``value`` to an array and check it, or raise :class:`PlissInputError`.

    Parameters
    ----------
    value : array_like
        The argument to check.
    name : str
        The argument's name, used in the message.
    ndim : int or tuple of int, optional
        Allowed numbers of dimensions.
    dtype : numpy dtype, optional
        Result dtype (``None`` keeps the input's).
    finite : bool
        Reject NaN and infinity.
    nonnegative : bool
        Reject negative entries.
    integral : bool
        Reject entries that are not whole numbers.
    min_rows : int
        Minimum length along the first axis.
    source : str, optional
        File the value came from, prefixed to the message.

    Returns
    -------
    numpy.ndarray
        A new or the same array; the input is never modified.
    """
    try:
        array = np.asarray(value) if dtype is None else np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise PlissInputError(
            f"{name}: expected a numeric array, got {_describe(value)} ({exc})", source=source
        ) from None
    if ndim is not None:
        allowed = (ndim,) if isinstance(ndim, int) else tuple(ndim)
        if array.ndim not in allowed:
            want = " or ".join(str(d) for d in allowed)
            unit = "dimension" if allowed == (1,) else "dimensions"
            raise PlissInputError(
                f"{name}: expected {want} {unit}, got shape {array.shape}", source=source
            )
    if array.ndim and array.shape[0] < min_rows:
        raise PlissInputError(
            f"{name}: expected at least {min_rows} rows, got {array.shape[0]}", source=source
        )
    if array.dtype.kind in "fc" and finite and array.size:
        _refuse_first(array, ~np.isfinite(array), "finite values", name, source)
    if nonnegative and array.size:
        _refuse_first(array, array < 0, "non-negative values", name, source)
    if integral and array.size and array.dtype.kind == "f":
        _refuse_first(array, array != np.round(array), "whole-number counts", name, source)
    return array


def _refuse_first(array: np.ndarray, bad: np.ndarray, expected: str, name: str,
                  source: str | None) -> None:
    """Raise naming the first element of ``array`` where ``bad`` holds, if any does."""
    if bad.any():
        where = np.argwhere(bad)[0]
        raise PlissInputError(
            f"{name}: expected {expected}, got {array[tuple(where)]} at index "
            f"{tuple(int(i) for i in where)}",
            source=source,
        )


def _identity(path) -> tuple:
    """What names one file or folder: its device and inode where it exists (so another
    spelling on a case-insensitive system, or a hard link, is the same), else its resolved
    path."""
    try:
        info = os.stat(path)
    except OSError:  # it does not exist (yet)
        return ("path", str(Path(path).resolve()))
    return ("file", info.st_dev, info.st_ino)


def same_path(a, b) -> bool:
    """Whether paths ``a`` and ``b`` name one file or folder: the same once resolved, or, both
    existing, the same on disk (another spelling on a case-insensitive system, a hard link)."""
    return Path(a).resolve() == Path(b).resolve() or _identity(a) == _identity(b)


def check_distinct(paths: Iterable, name: str) -> None:
    """Refuse a path given twice (the same file or folder under two spellings)."""
    paths = list(paths)
    identities = [_identity(p) for p in paths]
    seen = Counter(identities)
    twice = sorted(str(p) for p, identity in zip(paths, identities, strict=True)
                   if seen[identity] > 1)
    if twice:
        raise PlissInputError(f"{name}: {twice[0]} is given twice; give each source once")


MAX_LABEL_LENGTH = 200
"""Characters a label or category name may have: names are printed, drawn in legends and
written into reports, and a file from elsewhere may hold anything."""
_DIRECTION_CONTROLS = frozenset("\u202a\u202b\u202c\u202d\u202e\u2066\u2067\u2068\u2069"
                                "\u200e\u200f\u061c\u2028\u2029")  # and line separators


def check_label_names(names: Iterable[str], field: str, *, source: str | None = None
                      ) -> tuple[str, ...]:
    """Label or category names read from a file, refused when one holds a control character
    (a terminal escape, a NUL, a line break, a text direction override) or is longer than
    :data:`MAX_LABEL_LENGTH`; ``field`` names where they were read."""
    names = tuple(names)
    for name in names:
        bad = next((c for c in name if unicodedata.category(c) in ("Cc", "Cs")
                    or c in _DIRECTION_CONTROLS), None)
        if bad is not None:
            shown = name.encode("unicode_escape").decode("ascii")[:80]
            raise PlissInputError(f"{field}: the name '{shown}' holds the control character "
                                  f"U+{ord(bad):04X}; expected printable names", source=source)
        if len(name) > MAX_LABEL_LENGTH:
            raise PlissInputError(f"{field}: a name of {len(name)} characters ('{name[:40]}...'); "
                                  f"expected at most {MAX_LABEL_LENGTH}", source=source)
    return names


def check_choice(value: Any, name: str, choices: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``choices``; otherwise raise, listing them."""
    options = list(choices)
    if value not in options:
        raise PlissInputError(
            f"{name}: expected one of {', '.join(map(repr, options))}, got {value!r}"
        )
    return value


def check_positive(value: Any, name: str, *, strict: bool = True, integer: bool = False) -> float:
    """Return ``value`` as a number if it is positive (or non-negative when not ``strict``)."""
    kind = int if integer else float
    try:
        number = kind(value)
        if integer and number != value:
            raise ValueError
    except (TypeError, ValueError):
        raise PlissInputError(
            f"{name}: expected {'an integer' if integer else 'a number'}, got {_describe(value)}"
        ) from None
    if not np.isfinite(number) or (number <= 0 if strict else number < 0):
        bound = "> 0" if strict else ">= 0"
        raise PlissInputError(f"{name}: expected a finite number {bound}, got {value!r}")
    return number


def check_probability(value: Any, name: str, *, open_interval: bool = True) -> float:
    """Return ``value`` if it lies in (0, 1) (or [0, 1] when not ``open_interval``)."""
    number = check_positive(value, name, strict=False)
    if (open_interval and not 0 < number < 1) or number > 1:
        interval = "(0, 1)" if open_interval else "[0, 1]"
        raise PlissInputError(f"{name}: expected a probability in {interval}, got {value!r}")
    return number


SeedLike = int | np.integer | np.random.Generator | None
"""What every ``rng`` argument takes: a seed (>= 0), a Generator (used as it is) or None."""


def as_generator(rng: SeedLike) -> np.random.Generator:
    """Turn a seed, ``None`` or a :class:`numpy.random.Generator` into a Generator."""
    if isinstance(rng, np.random.Generator):
        return rng
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng < 0:
        raise PlissInputError(f"rng: expected a seed >= 0, got {rng}")
    if rng is None or isinstance(rng, (int, np.integer)):
        return np.random.default_rng(rng)
    raise PlissInputError(
        f"rng: expected an int seed or numpy.random.Generator, got {_describe(rng)}"
    )


def check_format_version(value: Any, current: int, *, source: str) -> int:
    """A file's ``version`` field, read by a reader of versions 1 to ``current``: an integer
    in that range (a JSON number or an ``.npz`` scalar), else an error naming ``source``."""
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value.item()
    if (isinstance(value, bool) or not isinstance(value, int | np.integer)
            or not 1 <= value <= current):
        raise PlissInputError(f"field 'version': this reader knows versions 1 to {current}, "
                              f"got {value!r}", source=source)
    return int(value)

