"""Differences of the log-gamma function and its derivatives, ``f(a + d) - f(a)``.

The DCM's likelihood and its fits (:mod:`pliss.changepoint.polya`) are sums of such
differences over words and frames. Taken as ``f(a + d) - f(a)`` they lose every digit once
``a`` is large beside ``d`` (precisions run to 1e10 and beyond); above ``a = 100`` they are
taken from the difference of Stirling's series instead, term by term and without
cancellation.
"""

from __future__ import annotations

import numpy as np
from scipy.special import digamma, gammaln, polygamma

__all__ = ["ASYMPTOTIC_ABOVE", "digamma_difference", "lgamma_difference", "polygamma_difference",
           "trigamma_difference"]


def polygamma_difference(x: np.ndarray, y: np.ndarray, order: int) -> np.ndarray:
    """``f(x) - f(y)`` with ``f`` = lgamma (order -1), digamma (0) or trigamma (1).

    Parameters
    ----------
    x, y : array_like
        Positive arguments (broadcast together).
    order : {-1, 0, 1}
        Which function.

    Returns
    -------
    ndarray
        The differences, without the cancellation of subtracting the two values where ``x``
        and ``y`` are large and close.
    """
    if order == -1:
        return lgamma_difference(y, x - y)
    if order == 0:
        return digamma_difference(y, x - y)
    return trigamma_difference(y, x - y)


# Above this the differences are taken from Stirling's series (truncation error < 1e-20):
# subtracting two lgamma values of 1e4 already loses three digits of a difference of one, and
# the fits of under-dispersed data send alpha to 1e15 and beyond.
ASYMPTOTIC_ABOVE = 100.0


def _series(a: np.ndarray, d: np.ndarray, terms) -> np.ndarray:
    """``sum_k c_k * ((a + d)**-k - a**-k)`` over ``terms = ((k, c_k), ...)``, each term
    without cancellation (``a > 0``, ``a + d > 0``): ``expm1(-k log1p(d / a)) / a**k``."""
    terms = np.array(terms, dtype=float)
    powers, coefficients = terms[:, :1], terms[:, 1:]
    return (coefficients * np.expm1(-powers * np.log1p(d / a)) / a**powers).sum(axis=0)


def _difference(a, d, exact, asymptotic) -> np.ndarray:
    """``f(a + d) - f(a)``: ``exact(a + d) - exact(a)`` up to ``ASYMPTOTIC_ABOVE``, above it
    ``asymptotic(a, d)`` (the difference of ``f``'s Stirling series, taken term by term)."""
    a, d = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(d, dtype=float))
    big = a > ASYMPTOTIC_ABOVE
    # One branch for every element is the common case: no masked copies then.
    if not big.any():
        return np.asarray(exact(a + d) - exact(a), order="C")  # C order, as the mixed case
    if big.all():  # the series takes flat arrays (its terms run along a new first axis)
        return asymptotic(a.ravel(), d.ravel()).reshape(a.shape)
    out = np.empty(a.shape)
    small = ~big
    out[small] = exact(a[small] + d[small]) - exact(a[small])
    out[big] = asymptotic(a[big], d[big])
    return out


# Stirling's series: lgamma(z) ~ (z - 1/2) log z - z + log(2 pi) / 2 + sum_k c_k z**-k, and
# its derivatives; the (k, c_k) of the terms beyond the logarithms.
_LGAMMA_TERMS = ((1, 1 / 12), (3, -1 / 360), (5, 1 / 1260), (7, -1 / 1680))
_DIGAMMA_TERMS = ((1, -1 / 2), (2, -1 / 12), (4, 1 / 120), (6, -1 / 252), (8, 1 / 240))
_TRIGAMMA_TERMS = ((1, 1.0), (2, 1 / 2), (3, 1 / 6), (5, -1 / 30), (7, 1 / 42), (9, -1 / 30))


def lgamma_difference(a, d) -> np.ndarray:
    """``lgamma(a + d) - lgamma(a)``, accurate also when ``a`` is much larger than ``d``."""
    return _difference(
        a,
        d,
        gammaln,
        lambda a, d: (a - 0.5) * np.log1p(d / a)
        + d * np.log(a + d)
        - d
        + _series(a, d, _LGAMMA_TERMS),
    )


def digamma_difference(a, d) -> np.ndarray:
    """``digamma(a + d) - digamma(a)``, accurate also when ``a`` is much larger than ``d``."""
    return _difference(
        a, d, digamma, lambda a, d: np.log1p(d / a) + _series(a, d, _DIGAMMA_TERMS)
    )


def trigamma_difference(a, d) -> np.ndarray:
    """``trigamma(a + d) - trigamma(a)``, accurate also when ``a`` is much larger than ``d``."""
    return _difference(
        a, d, lambda x: polygamma(1, x), lambda a, d: _series(a, d, _TRIGAMMA_TERMS)
    )
