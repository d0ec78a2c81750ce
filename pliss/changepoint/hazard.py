"""Hazard functions: the prior probability that a segment ends at the next sample.

A hazard maps the run lengths of the current hypotheses to ``log H(r + 1)``, the log
probability that a segment which has lasted ``r + 1`` samples ends before the next one
(eq. 4 of the PLISS paper). Any object with a ``log_hazard(run_lengths)`` method serves.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import check_positive


class Hazard(Protocol):
    """What the change-point filters need of a hazard."""

    def log_hazard(self, run_lengths: np.ndarray) -> np.ndarray:
        """``log H(r + 1)`` for run lengths ``(n,)`` int; returns ``(n,)`` float."""
        ...


def constant_log_hazard(hazard: Hazard) -> float | None:
    """``log H`` if ``hazard`` says it does not depend on the run length, else None.

    A hazard advertises this with a float attribute ``constant_log_hazard``; the filters then
    skip per-hypothesis hazard arithmetic.
    """
    value = getattr(hazard, "constant_log_hazard", None)
    return None if value is None else float(value)


class ConstantHazard:
    """``H = 1 / lambda``: segment lengths are geometric with mean ``lambda`` samples.

    Parameters
    ----------
    expected_length : float
        ``lambda``, the expected segment length in samples; must be > 1.

    Examples
    --------
    >>> import numpy as np
    >>> ConstantHazard(expected_length=250).log_hazard(np.arange(3)).round(3)
    array([-5.521, -5.521, -5.521])
    """

    def __init__(self, expected_length: float = 250.0):
        expected_length = check_positive(expected_length, "expected_length")
        if expected_length <= 1:
            raise PlissInputError(
                f"expected_length: expected a segment length > 1 sample, got {expected_length}"
            )
        self.expected_length = expected_length
        self.constant_log_hazard = -float(np.log(expected_length))

    def __repr__(self) -> str:
        return f"ConstantHazard(expected_length={self.expected_length:g})"

    def log_hazard(self, run_lengths: np.ndarray) -> np.ndarray:
        """``log H(r + 1) = -log(expected_length)`` for every run length ``(n,)``."""
        return np.full(np.shape(run_lengths), self.constant_log_hazard)
