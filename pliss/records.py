"""Equality of the toolkit's value records: frozen dataclasses that hold arrays.

A dataclass's own ``==`` compares its fields as tuples, which for array fields raises
("the truth value of an array ... is ambiguous"). The records compare field by field
instead, arrays by their shape and values (NaN equal to NaN), and are not hashable.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np


def same_fields(first: Any, second: Any) -> bool:
    """``first == second`` for two records of one class: every compared field equal, arrays by value
    (``NotImplemented`` for another class, so Python tries the other side)."""
    if type(first) is not type(second):
        return NotImplemented
    return all(_equal(getattr(first, f.name), getattr(second, f.name))
               for f in dataclasses.fields(first) if f.compare)


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            return False
        numeric = a.dtype.kind in "fc" and b.dtype.kind in "fc"
        return bool(np.array_equal(a, b, equal_nan=numeric))
    if dataclasses.is_dataclass(a) and not isinstance(a, type) and type(a) is type(b):
        return same_fields(a, b)  # a record inside a record (a place's training views)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_equal(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):
        return type(a) is type(b) and len(a) == len(b) and all(map(_equal, a, b))
    if isinstance(a, float) and isinstance(b, float) and a != a and b != b:
        return True  # NaN, as in the arrays
    return bool(a == b)
