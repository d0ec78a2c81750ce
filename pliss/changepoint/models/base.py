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
"""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np


class ObservationModel(Protocol):
    """Protocol of an observation model (see the module docstring)."""

    def check_sample(self, x: Any) -> np.ndarray: ...

    def prior_state(self) -> Any: ...

    def log_predictive(self, state: Any, x: np.ndarray) -> np.ndarray: ...

    def update(self, state: Any, x: np.ndarray) -> Any: ...

    def concat(self, first: Any, second: Any) -> Any: ...

    def take(self, state: Any, indices: np.ndarray) -> Any: ...


def stack_fields(first: dict, second: dict) -> dict:
    """Concatenate two dict-of-array states along the hypothesis axis."""
    return {key: np.concatenate([first[key], second[key]]) for key in first}


def take_fields(state: dict, indices: np.ndarray) -> dict:
    """Select hypotheses of a dict-of-array state."""
    return {key: value[indices] for key, value in state.items()}
