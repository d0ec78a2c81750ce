"""Count vectors with a conjugate Dirichlet prior on the segment's word probabilities.

Each sample is a histogram ``x`` of ``D`` non-negative integer counts drawn from a multinomial
whose parameter ``theta`` is shared by the whole segment, ``theta ~ Dirichlet(alpha0)``. The
statistic of a segment is ``alpha0 + counts`` and the predictive of the next histogram is the
Dirichlet-multinomial (Polya) mass with that parameter.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pliss.changepoint.models.base import stack_fields, take_fields
from pliss.changepoint.polya import check_alpha, dcm_log_pmf_sparse
from pliss.errors import PlissInputError
from pliss.validation import check_array


class DirichletMultinomialModel:
    """Conjugate Dirichlet-multinomial observation model.

    Parameters
    ----------
    alpha0 : (D,) array of float > 0
        Dirichlet prior of each segment's word probabilities.

    Examples
    --------
    >>> model = DirichletMultinomialModel(alpha0=np.ones(3))
    >>> state = model.update(model.prior_state(), np.array([2, 0, 0]))
    >>> round(float(np.exp(model.log_predictive(state, np.array([1, 0, 0]))[0])), 6)
    0.6
    """

    name = "dirichlet-multinomial"

    def __init__(self, *, alpha0):
        self.alpha0 = check_alpha(alpha0, "alpha0")
        self.dim = self.alpha0.shape[0]

    def __repr__(self) -> str:
        return f"DirichletMultinomialModel(dim={self.dim}, |alpha0|={self.alpha0.sum():.4g})"

    def check_sample(self, x: Any) -> np.ndarray:
        """One sample ``x`` checked for this model (shape, values), as an array; a bad one is
        a :class:`~pliss.errors.PlissInputError` naming what was expected."""
        return check_counts(x, self.dim)

    def prior_state(self) -> dict:
        """The statistic of an empty segment, stacked with one hypothesis."""
        return {"alpha": self.alpha0[None, :].copy()}

    def log_predictive(self, state: dict, x: np.ndarray) -> np.ndarray:
        """``(N,)`` natural-log predictive density (mass, for counts) of the next sample ``x``
        under each of the state's ``N`` stacked hypotheses."""
        return dcm_log_pmf_sparse(x, state["alpha"])

    def update(self, state: dict, x: np.ndarray) -> dict:
        """Each hypothesis's statistic after absorbing ``x`` (the input is not modified)."""
        return {"alpha": state["alpha"] + x[None, :]}

    def concat(self, first: dict, second: dict) -> dict:
        """The two states stacked along the hypothesis axis, ``first``'s rows first."""
        return stack_fields(first, second)

    def take(self, state: dict, indices: np.ndarray) -> dict:
        """The hypotheses at ``indices`` ``(K,)`` int, in that order."""
        return take_fields(state, indices)


MAX_COUNT = 2**53
"""Largest count of a histogram bin (the largest whole number a float holds exactly)."""


def check_counts(x: Any, dim: int, name: str = "sample") -> np.ndarray:
    """Validate one histogram: ``(dim,)`` non-negative whole numbers; returns int64."""
    x = check_array(x, name, ndim=1, nonnegative=True, integral=True)
    if x.size and float(x.max()) > MAX_COUNT:  # past it, floats hold no whole numbers
        raise PlissInputError(f"{name}: expected counts of at most 2^53, got {float(x.max()):g}")
    if x.shape[0] != dim:
        raise PlissInputError(f"{name}: expected a histogram of {dim} bins, got {x.shape[0]}")
    return x.astype(np.int64)
