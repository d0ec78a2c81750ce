"""The observation-model protocol the change-point filters consume.

A model describes the data of one segment through a conjugate (or otherwise updatable)
statistic. The filters hold one statistic per run-length hypothesis, *stacked* along a
leading axis so that every operation is vectorised over hypotheses. The protocol is five
methods, all pure (inputs are never modified):

``prior_state()``
    The statistic of an empty segment, stacked with one hypothesis.
``log_predictive(state, x)``
    ``(n,)`` log density (or mass) of the next sample ``x`` under each hypothesis.
``update(state, x)``
    Each hypothesis's statistic after absorbing ``x``.
``concat(first, second)``
    Stack two states (the fresh segment goes first).
``take(state, indices)``
    The hypotheses at ``indices``, in that order.

``check_sample(x)`` validates one sample and returns it as an array.

Two optional methods let a model with large statistics skip copies; a filter uses them when
both are present, and their results equal the five's:

``concat_take(first, second, indices)``
    ``take(concat(first, second), indices)`` (every row for None), in one copy.
``update_in_place(state, x)``
    ``update(state, x)``, free to overwrite ``state``'s arrays: the filters call it only on
    a state they have just gathered and hold alone.
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class ObservationModel(Protocol):
    """Protocol of an observation model (see the module docstring)."""

    def check_sample(self, x: Any) -> np.ndarray:
        """One sample ``x`` checked for this model (shape, values), as an array; a bad one is
        a :class:`~pliss.errors.PlissInputError` naming what was expected."""

    def prior_state(self) -> Any:
        """The statistic of an empty segment, stacked with one hypothesis."""

    def log_predictive(self, state: Any, x: np.ndarray) -> np.ndarray:
        """``(N,)`` natural-log predictive density (mass, for counts) of the next sample ``x``
        under each of the state's ``N`` stacked hypotheses."""

    def update(self, state: Any, x: np.ndarray) -> Any:
        """Each hypothesis's statistic after absorbing ``x`` (the input is not modified)."""

    def concat(self, first: Any, second: Any) -> Any:
        """The two states stacked along the hypothesis axis, ``first``'s rows first."""

    def take(self, state: Any, indices: np.ndarray) -> Any:
        """The hypotheses at ``indices`` ``(K,)`` int, in that order."""


def stack_fields(first: dict, second: dict) -> dict:
    """Concatenate two dict-of-array states along the hypothesis axis."""
    return {key: np.concatenate([first[key], second[key]]) for key in first}


def take_fields(state: dict, indices: np.ndarray) -> dict:
    """Select hypotheses of a dict-of-array state."""
    return {key: value[indices] for key, value in state.items()}


def concat_take_fields(first: dict, second: dict, indices: np.ndarray | None,
                       padded: tuple[str, ...] = ()) -> dict:
    """``take_fields(stack_fields(first, second), indices)`` (every row for None) written
    once into fresh arrays. The fields named in ``padded`` are 2-D with columns that may
    differ in number between the two; the narrower is padded with zeros."""
    n_first = next(iter(first.values())).shape[0]
    n_second = next(iter(second.values())).shape[0]
    if indices is None:
        from_first, from_second = np.arange(n_first), np.arange(n_second)
    else:
        indices = np.asarray(indices)
        split = int(np.searchsorted(indices, n_first))
        # The one-copy path takes whole-number indices in range, those of ``first`` before
        # those of ``second``, and fields of one dtype; anything else is the two-copy way
        # (which also raises on an index out of range, as ``take`` does).
        if not (indices.ndim == 1 and indices.dtype.kind in "iu"
                and (indices.size == 0 or (indices.min() >= 0
                                           and indices.max() < n_first + n_second))
                and np.all(indices[:split] < n_first) and np.all(indices[split:] >= n_first)
                and all(first[key].dtype == second[key].dtype for key in first)):
            return take_fields(stack_fields_padded(first, second, padded), indices)
        from_first, from_second = indices[:split], indices[split:] - n_first
    count = from_first.size
    out = {}
    for key, a in first.items():
        b = second[key]
        if key in padded:
            width = max(a.shape[1], b.shape[1])
            rows = np.zeros((count + from_second.size, width), dtype=np.result_type(a, b))
            rows[:count, : a.shape[1]] = a[from_first]
            rows[count:, : b.shape[1]] = b[from_second]
        else:
            rows = np.empty((count + from_second.size, *a.shape[1:]), np.result_type(a, b))
            np.take(a, from_first, axis=0, out=rows[:count], mode="clip")
            np.take(b, from_second, axis=0, out=rows[count:], mode="clip")
        out[key] = rows
    return out


def stack_fields_padded(first: dict, second: dict, padded: tuple[str, ...]) -> dict:
    """:func:`stack_fields` with the 2-D fields named in ``padded`` padded with zero columns
    to the wider of the two."""
    out = {}
    for key, a in first.items():
        b = second[key]
        if key in padded:
            width = max(a.shape[1], b.shape[1])
            a = np.pad(a, ((0, 0), (0, width - a.shape[1])))
            b = np.pad(b, ((0, 0), (0, width - b.shape[1])))
        out[key] = np.concatenate([a, b])
    return out
