"""Gaussian data with unknown mean and variance per segment (Normal-Gamma prior).

Each of the ``D`` dimensions is independent with its own mean and precision; the prior on
``(mu, tau)`` is ``Normal(mu | mu0, 1 / (kappa0 tau)) Gamma(tau | alpha0, beta0)`` and the
posterior predictive of the next sample is a Student-t with ``2 alpha`` degrees of freedom,
location ``mu`` and squared scale ``beta (kappa + 1) / (alpha kappa)`` (Murphy 2007, eq. 110).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.special import gammaln

from pliss.changepoint.models.base import stack_fields, take_fields
from pliss.errors import PlissInputError
from pliss.validation import check_array, check_positive

MAX_MAGNITUDE = 1e150
"""Largest magnitude of a sample's values and of a prior parameter (the model squares
them)."""


class GaussianModel:
    """Normal-Gamma observation model for ``(D,)`` real vectors (``D = 1`` for a series).

    Parameters
    ----------
    dim : int
        Dimension ``D`` of each sample.
    mu0 : float or (D,) array
        Prior mean.
    kappa0 : float
        Prior pseudo-count on the mean (> 0).
    alpha0, beta0 : float or (D,) array
        Prior Gamma shape and rate of each dimension's precision (> 0).

    Examples
    --------
    >>> model = GaussianModel(dim=1)
    >>> state = model.prior_state()
    >>> float(model.log_predictive(state, np.array([0.0]))[0].round(4))
    -1.3863
    """

    name = "gaussian"

    def __init__(self, *, dim: int = 1, mu0=0.0, kappa0: float = 1.0, alpha0=1.0, beta0=1.0):
        self.dim = int(check_positive(dim, "dim", integer=True))
        self.kappa0 = check_positive(kappa0, "kappa0")
        for name, value in (("mu0", mu0), ("alpha0", alpha0), ("beta0", beta0)):
            value = check_array(value, name, ndim=(0, 1))
            if value.ndim and value.shape[0] not in (1, self.dim):
                raise PlissInputError(f"{name}: expected one value or dim = {self.dim} values, "
                                      f"got {value.shape[0]}")
            _check_magnitude(value, name)
            if name != "mu0" and not np.all(value > 0):
                raise PlissInputError(f"{name}: expected values > 0, got {value}")
            setattr(self, name, np.broadcast_to(value, (self.dim,)).copy())

    def __repr__(self) -> str:
        return (
            f"GaussianModel(dim={self.dim}, mu0={self.mu0.tolist()}, kappa0={self.kappa0:g}, "
            f"alpha0={self.alpha0.tolist()}, beta0={self.beta0.tolist()})"
        )

    def check_sample(self, x: Any) -> np.ndarray:
        """One sample ``x`` checked for this model (shape, values), as an array; a bad one is
        a :class:`~pliss.errors.PlissInputError` naming what was expected."""
        x = check_array(x, "sample", ndim=(0, 1)).reshape(-1)
        if x.shape[0] != self.dim:
            raise PlissInputError(f"sample: expected {self.dim} values, got {x.shape[0]}")
        _check_magnitude(x, "sample")
        return x

    def prior_state(self) -> dict:
        """The statistic of an empty segment, stacked with one hypothesis."""
        # kappa = kappa0 + n and alpha = alpha0 + n / 2 follow from the count n, so the state
        # keeps n and the terms that depend on it alone come from a cached table.
        return {
            "n": np.zeros(1, dtype=np.int64),
            "mu": self.mu0[None, :].copy(),
            "beta": self.beta0[None, :].copy(),
        }

    def _count_terms(self, n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Cached ``(log normaliser of the Student-t, alpha)`` per count ``n``, each ``(N, D)``."""
        table = getattr(self, "_table", None)
        needed = int(n.max()) + 1
        if table is None or table[0].shape[0] < needed:
            size = max(needed, 2 * (0 if table is None else table[0].shape[0]), 64)
            alpha = self.alpha0[None, :] + 0.5 * np.arange(size)[:, None]
            df = 2.0 * alpha
            log_norm = gammaln(0.5 * (df + 1.0)) - gammaln(0.5 * df) - 0.5 * np.log(np.pi * df)
            self._table = table = (log_norm, alpha)
        return table[0][n], table[1][n]

    def log_predictive(self, state: dict, x: np.ndarray) -> np.ndarray:
        """``(N,)`` natural-log predictive density (mass, for counts) of the next sample ``x``
        under each of the state's ``N`` stacked hypotheses."""
        n, mu, beta = state["n"], state["mu"], state["beta"]
        log_norm, alpha = self._count_terms(n)
        kappa = (self.kappa0 + n)[:, None]
        scale2 = beta * (kappa + 1.0) / (alpha * kappa)
        z2 = (x[None, :] - mu) ** 2 / (scale2 * 2.0 * alpha)
        log_pdf = log_norm - 0.5 * np.log(scale2) - (alpha + 0.5) * np.log1p(z2)
        return log_pdf.sum(axis=1)

    def update(self, state: dict, x: np.ndarray) -> dict:
        """Each hypothesis's statistic after absorbing ``x`` (the input is not modified)."""
        n, mu, beta = state["n"], state["mu"], state["beta"]
        k = (self.kappa0 + n)[:, None]
        return {
            "n": n + 1,
            "mu": (k * mu + x[None, :]) / (k + 1.0),
            "beta": beta + k * (x[None, :] - mu) ** 2 / (2.0 * (k + 1.0)),
        }

    def concat(self, first: dict, second: dict) -> dict:
        """The two states stacked along the hypothesis axis, ``first``'s rows first."""
        return stack_fields(first, second)

    def take(self, state: dict, indices: np.ndarray) -> dict:
        """The hypotheses at ``indices`` ``(K,)`` int, in that order."""
        return take_fields(state, indices)


def _check_magnitude(values: np.ndarray, name: str) -> None:
    """Refuse values the model would overflow squaring, naming the largest."""
    values = np.atleast_1d(values)
    largest = int(np.argmax(np.abs(values))) if values.size else 0
    if values.size and abs(values[largest]) > MAX_MAGNITUDE:
        raise PlissInputError(f"{name}: expected magnitudes of at most {MAX_MAGNITUDE:g} (the "
                              f"model squares them), got {values[largest]:g} at {largest}")

