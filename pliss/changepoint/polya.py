"""The Dirichlet compound multinomial (multivariate Polya) distribution.

The log mass of a histogram ``y`` of ``n`` counts over ``W`` words is eq. 12 of the PLISS
paper (here with its full normaliser, the multinomial coefficient)::

    log P(y | alpha) = log n! - sum_w log n_w! + lgamma(A) - lgamma(n + A)
                       + sum_w [lgamma(n_w + alpha_w) - lgamma(alpha_w)],   A = sum_w alpha_w

Two misprints of the paper are mended: eq. 12 prints ``prod_w n_w`` where the coefficient
has ``prod_w n_w!`` (not a constant a proportionality absorbs: 2.5 nats on ``(3,0,2,1,0,4)``),
and eq. 13's denominator is ``psi(n_d + A)``, not ``psi(n_dw + alpha_w)``. A *set* of
histograms is scored as the product of their masses, one ``theta`` a frame as the paper's
Fig. 4 and eq. 13 have it (its text after eq. 12 pools a set's counts into one histogram,
one ``theta`` for all); the filter's predictive (eq. 5) and the novelty statistic (eq. 8)
both rest on it.

Sufficient statistics
---------------------
Everything the likelihood of a *set* of histograms and its fixed-point and Newton fits need
is, per word, the histogram of the count values that word took (how many frames had
``n_dw = k``), plus the histogram of the frame totals. Since ``psi(k + a) - psi(a) =
sum_{j<k} 1 / (a + j)``, the per-word count histogram is kept as *exceedance counts*
``exceed[w, j] = #{d : n_dw > j}`` for ``j < cap`` (a dense ``(W, cap)`` array: each sum then
costs a few divisions), and counts at or above ``cap`` are kept exactly in a sparse tail of
``(word, count, multiplicity)`` triples. The cost of a fit is independent of how many frames
the set holds. :class:`PolyaStatistics` holds one set; :mod:`pliss.changepoint.models.dcm`
stacks many for the change-point filter.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.special import gammaln

from pliss.changepoint.gamma_differences import (
    lgamma_difference,
    polygamma_difference,
)
from pliss.errors import PlissInputError
from pliss.validation import check_array

DEFAULT_CAP = 16
# Largest precision sum(alpha) a fit may reach. Histograms less variable than multinomial draws
# have their maximum likelihood at alpha -> infinity (the multinomial); at 1e10 the DCM is that
# limit to within n**2 / 1e10 nats for a histogram of n counts.
MAX_PRECISION = 1e10


def check_alpha(alpha, name: str = "alpha") -> np.ndarray:
    """Validate a Dirichlet parameter: ``(W,)`` finite floats > 0."""
    alpha = check_array(alpha, name, ndim=1)
    if alpha.size == 0 or not np.all(alpha > 0):
        raise PlissInputError(f"{name}: expected a non-empty vector of values > 0")
    return alpha


def log_multinomial_coefficient(counts: np.ndarray) -> np.ndarray:
    """``log n! - sum_w log n_w!`` of histograms ``(..., W)``; returns ``(...)``."""
    counts = np.asarray(counts, dtype=float)
    return gammaln(counts.sum(axis=-1) + 1.0) - gammaln(counts + 1.0).sum(axis=-1)


def dcm_log_pmf(counts: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Log mass of histograms under a DCM (dense reference implementation).

    Parameters
    ----------
    counts : (..., W) array of non-negative integers
    alpha : (W,) array of float > 0

    Returns
    -------
    (...) float
        ``log P(counts | alpha)``, equal to ``scipy.stats.dirichlet_multinomial.logpmf``.
    """
    counts = np.asarray(counts, dtype=float)
    a_sum = alpha.sum()
    n = counts.sum(axis=-1)
    return (
        log_multinomial_coefficient(counts)
        - lgamma_difference(a_sum, n)
        + lgamma_difference(alpha, counts).sum(axis=-1)
    )


def dcm_log_pmf_sparse(counts: np.ndarray, alphas: np.ndarray) -> np.ndarray:
    """Log mass of one histogram under many DCMs, touching only the non-zero bins.

    Parameters
    ----------
    counts : (W,) int
        One histogram.
    alphas : (N, W) float
        One Dirichlet parameter per row.

    Returns
    -------
    (N,) float
    """
    nonzero = np.flatnonzero(counts)
    x = counts[nonzero].astype(float)
    n = x.sum()
    a_sum = alphas.sum(axis=1)
    a_nz = alphas[:, nonzero]
    coefficient = gammaln(n + 1.0) - gammaln(x + 1.0).sum()
    return coefficient - lgamma_difference(a_sum, n) + lgamma_difference(a_nz, x).sum(axis=1)


@dataclass
class PolyaStatistics:
    """Sufficient statistics of a set of histograms for DCM likelihoods and fits.

    Attributes
    ----------
    n_docs : int
        Number of histograms absorbed.
    exceed : (W, cap) float
        ``exceed[w, j]`` = number of histograms with ``n_w > j``.
    tail : dict
        ``(w, k) -> multiplicity`` for counts ``k >= cap`` (exact).
    totals : dict
        ``n -> multiplicity`` of histogram totals.
    log_coefficient : float
        Sum of the histograms' log multinomial coefficients.
    """

    dim: int
    cap: int = DEFAULT_CAP
    n_docs: int = 0
    exceed: np.ndarray = field(default=None)
    tail: dict = field(default_factory=dict)
    totals: dict = field(default_factory=dict)
    log_coefficient: float = 0.0

    def __post_init__(self):
        if self.exceed is None:
            self.exceed = np.zeros((self.dim, self.cap))

    @classmethod
    def from_histograms(cls, histograms: np.ndarray, *, cap: int = DEFAULT_CAP) -> PolyaStatistics:
        """Statistics of ``(M, W)`` count histograms."""
        histograms = check_array(histograms, "histograms", ndim=2, nonnegative=True, integral=True)
        histograms = histograms.astype(np.int64)
        stats = cls(dim=histograms.shape[1], cap=cap)
        stats.n_docs = histograms.shape[0]
        # exceed[w, j] = #{d : n_dw > j}: the reversed cumulative sum of each word's count
        # histogram below the cap.
        below = np.minimum(histograms, cap)
        flat = (np.arange(stats.dim) * (cap + 1) + below).ravel()
        counts = np.bincount(flat, minlength=stats.dim * (cap + 1)).reshape(stats.dim, cap + 1)
        stats.exceed[:] = np.cumsum(counts[:, ::-1], axis=1)[:, ::-1][:, 1:]
        rows, words = np.nonzero(histograms >= cap)
        if rows.size:
            # One integer key per (word, count), ordered as (word, count) pairs are.
            values = histograms[rows, words]
            width = int(values.max()) + 1
            keys, mult = np.unique(words * width + values, return_counts=True)
            stats.tail = {(int(k // width), int(k % width)): int(m)
                          for k, m in zip(keys, mult, strict=True)}
        totals, mult = np.unique(histograms.sum(axis=1), return_counts=True)
        stats.totals = {int(n): int(m) for n, m in zip(totals, mult, strict=True)}
        stats.log_coefficient = float(log_multinomial_coefficient(histograms).sum())
        return stats

    def add(self, counts: np.ndarray) -> None:
        """Absorb one ``(W,)`` integer histogram (in place)."""
        counts = np.asarray(counts, dtype=np.int64)
        self.n_docs += 1
        self.exceed += counts[:, None] > np.arange(self.cap)[None, :]
        for w in np.flatnonzero(counts >= self.cap):
            key = (int(w), int(counts[w]))
            self.tail[key] = self.tail.get(key, 0) + 1
        n = int(counts.sum())
        self.totals[n] = self.totals.get(n, 0) + 1
        self.log_coefficient += float(log_multinomial_coefficient(counts))

    def merged(self, other: PolyaStatistics) -> PolyaStatistics:
        """Statistics of both sets of histograms (a new object)."""
        if (other.dim, other.cap) != (self.dim, self.cap):
            raise PlissInputError(f"other: expected statistics of {self.dim} words capped at "
                                  f"{self.cap}, got {other.dim} capped at {other.cap}")
        out = PolyaStatistics(dim=self.dim, cap=self.cap, n_docs=self.n_docs + other.n_docs,
                              exceed=self.exceed + other.exceed,
                              log_coefficient=self.log_coefficient + other.log_coefficient)
        for target, first, second in ((out.tail, self.tail, other.tail),
                                      (out.totals, self.totals, other.totals)):
            target.update(first)
            for key, count in second.items():
                target[key] = target.get(key, 0) + count
        return out

    def _tail_arrays(self):
        if not self.tail:
            empty = np.zeros(0)
            return empty.astype(np.int64), empty, empty
        keys = np.array(list(self.tail.keys()), dtype=np.int64)
        return keys[:, 0], keys[:, 1].astype(float), np.array(list(self.tail.values()), dtype=float)

    def _total_arrays(self):
        return (
            np.array(list(self.totals.keys()), dtype=float),
            np.array(list(self.totals.values()), dtype=float),
        )

    def arrays(self) -> _StatisticArrays:
        """The statistics as arrays, for the many sums of one fit; valid until the next
        :meth:`add` (the exceedance counts are shared, the tail and totals copied)."""
        return _StatisticArrays(self.dim, self.cap, self.exceed, *self._tail_arrays(),
                                *self._total_arrays(), self.log_coefficient)

    def sums(self, alpha: np.ndarray, *, order: int) -> tuple[np.ndarray, float]:
        """Per-word and total sums over histograms of a polygamma difference.

        ``order=-1`` gives ``sum_d [lgamma(n_dw + a_w) - lgamma(a_w)]`` and
        ``sum_d [lgamma(n_d + A) - lgamma(A)]``; ``order=0`` the digamma differences
        (``psi``); ``order=1`` the trigamma differences.

        Returns
        -------
        per_word : (W,) float
        total : float
        """
        return self.arrays().sums(alpha, order=order)

    def log_likelihood(self, alpha: np.ndarray) -> float:
        """``sum_d log P(y_d | alpha)`` over the absorbed histograms."""
        return self.arrays().log_likelihood(alpha)


@dataclass(frozen=True)
class _StatisticArrays:
    """:class:`PolyaStatistics` with its tail and totals as arrays (``words``, ``values``,
    ``mult``; ``totals``, ``total_mult``): a fit sums over them dozens of times."""

    dim: int
    cap: int
    exceed: np.ndarray
    words: np.ndarray
    values: np.ndarray
    mult: np.ndarray
    totals: np.ndarray
    total_mult: np.ndarray
    log_coefficient: float

    def sums(self, alpha: np.ndarray, *, order: int) -> tuple[np.ndarray, float]:
        """:meth:`PolyaStatistics.sums`."""
        shifted = alpha[:, None] + np.arange(self.cap)[None, :]
        if order == -1:
            per_word = (self.exceed * np.log(shifted)).sum(axis=1)
        elif order == 0:
            per_word = (self.exceed / shifted).sum(axis=1)
        else:
            per_word = -(self.exceed / shifted**2).sum(axis=1)
        if self.words.size:
            a = alpha[self.words]
            f = polygamma_difference(self.values + a, self.cap + a, order)
            per_word = per_word + np.bincount(self.words, weights=self.mult * f,
                                              minlength=self.dim)
        a_sum = alpha.sum()
        total = float((self.total_mult
                       * polygamma_difference(self.totals + a_sum, a_sum, order)).sum())
        return per_word, total

    def log_likelihood(self, alpha: np.ndarray) -> float:
        """:meth:`PolyaStatistics.log_likelihood`."""
        per_word, total = self.sums(alpha, order=-1)
        return float(self.log_coefficient + per_word.sum() - total)


@dataclass(frozen=True)
class PolyaFit:
    """Result of a DCM parameter fit.

    Attributes
    ----------
    alpha : (W,) float
        The estimate.
    log_likelihood : float
        ``sum_d log P(y_d | alpha)`` at the estimate (the prior term excluded).
    n_iter : int
        Iterations taken.
    converged : bool
        Whether the relative change fell below ``tol``.
    """

    alpha: np.ndarray
    log_likelihood: float
    n_iter: int
    converged: bool


def initial_alpha(stats: PolyaStatistics, floor: float = 1e-3) -> np.ndarray:
    """A starting point for the fits: pooled word proportions times a moderate precision."""
    mass = stats.exceed.sum(axis=1)  # sum_d n_dw for counts below the cap
    words, values, mult = stats._tail_arrays()
    if words.size:
        mass = mass + np.bincount(words, weights=mult * (values - stats.cap), minlength=stats.dim)
    proportions = (mass + floor) / (mass.sum() + floor * stats.dim)
    return proportions * max(stats.dim / 4.0, 1.0)


def fit_alpha(
    stats: PolyaStatistics,
    *,
    method: str = "newton",
    alpha_init: np.ndarray | None = None,
    prior_alpha: np.ndarray | None = None,
    prior_strength: float = 0.0,
    tol: float = 1e-10,
    max_iter: int = 1000,
    floor: float = 1e-8,
) -> PolyaFit:
    """Maximum-likelihood (or MAP) DCM parameter from sufficient statistics.

    Without a prior this maximises ``sum_d log P(y_d | alpha)`` by Minka's fixed point
    (eq. 13 of the PLISS paper) or by Minka's Newton iteration, whose Hessian is a diagonal
    plus a rank-one term and so costs O(W) per step. With ``prior_alpha`` and
    ``prior_strength = tau > 0`` each ``alpha_w`` gets an independent Gamma prior of shape
    ``1 + tau * prior_alpha_w`` and rate ``tau``, whose mode is ``prior_alpha_w``: this is the
    regularisation the online segment models use (see :mod:`pliss.changepoint.models.dcm`).

    Parameters
    ----------
    stats : PolyaStatistics
    method : {"newton", "fixed-point"}
    alpha_init : (W,) float, optional
        Starting point; :func:`initial_alpha` when omitted.
    prior_alpha : (W,) float, optional
    prior_strength : float
        ``tau`` (0: maximum likelihood).
    tol : float
        Stop when the largest relative change of ``alpha`` is below this.
    max_iter : int
    floor : float
        Smallest value an entry may take (a word never seen has maximum-likelihood 0).

    Returns
    -------
    PolyaFit
    """
    if method not in ("newton", "fixed-point"):
        raise PlissInputError(f"method: expected 'newton' or 'fixed-point', got {method!r}")
    if stats.n_docs == 0 and prior_strength == 0:
        raise PlissInputError("stats: cannot fit a DCM to zero histograms without a prior")
    alpha = initial_alpha(stats) if alpha_init is None else check_alpha(alpha_init, "alpha_init")
    arrays = stats.arrays()
    shape_minus_one = prior_strength * prior_alpha if prior_strength > 0 else 0.0
    converged = False
    n_iter = 0
    objective = None  # at alpha, when a Newton step has computed it
    for n_iter in range(1, max_iter + 1):  # noqa: B007 (n_iter is reported)
        if method == "fixed-point":
            new = np.maximum(fixed_point_step(arrays, alpha, shape_minus_one, prior_strength),
                             floor)
        else:
            new, objective = _newton_step(arrays, alpha, shape_minus_one, prior_strength, floor,
                                          objective, tol)
        precision = new.sum()
        if precision > MAX_PRECISION:
            new, objective = new * (MAX_PRECISION / precision), None
        change = np.max(np.abs(new - alpha) / alpha)
        alpha = new
        if change < tol:
            converged = True
            break
    return PolyaFit(alpha, arrays.log_likelihood(alpha), n_iter, converged)


def fixed_point_step(stats, alpha, shape_minus_one=0.0, rate=0.0) -> np.ndarray:
    """One step of Minka's fixed point, with the Gamma-prior terms when given; ``stats`` is a
    :class:`PolyaStatistics` or its :meth:`~PolyaStatistics.arrays`."""
    numerator, denominator = stats.sums(alpha, order=0)
    return (alpha * numerator + shape_minus_one) / (denominator + rate)


# The objective's relative rounding: it sums thousands of terms, so two values within this
# share of each other are equal as far as a line search can tell.
_OBJECTIVE_ROUNDING = 1e-11


def _newton_step(arrays, alpha, shape_minus_one, rate, floor, before, tol):
    """One Newton step from ``alpha``, and the objective at the new point (None when the step
    fell back to the fixed point or was below ``tol``); ``before`` is the objective at
    ``alpha`` when known."""
    digamma_w, digamma_total = arrays.sums(alpha, order=0)
    trigamma_w, trigamma_total = arrays.sums(alpha, order=1)
    gradient = digamma_w - digamma_total + shape_minus_one / alpha - rate
    q = trigamma_w - shape_minus_one / alpha**2  # diagonal of the Hessian
    z = -trigamma_total  # the rank-one term: H = diag(q) + z 1 1^T
    # Words never seen (and without a prior) have no curvature: their ML value is 0.
    active = q < 0
    new = np.full_like(alpha, floor)
    if not active.any():
        return new, None
    g, qa = gradient[active], q[active]
    b = np.sum(g / qa) / (1.0 / z + np.sum(1.0 / qa)) if z != 0 else 0.0
    step = (g - b) / qa
    current = alpha[active]
    if np.dot(g, step) >= 0:
        # Far from the optimum the Hessian need not be negative definite (its rank-one term
        # is positive) and the step then descends: no step size would help.
        return np.maximum(fixed_point_step(arrays, alpha, shape_minus_one, rate), floor), None
    candidate = current - step
    if np.all(candidate > 0) and np.max(np.abs(step) / current) < tol:
        # The fit stops on this step: at that size the objective's change is rounding, and a
        # line search on it would only halve the step (the fit has converged either way).
        new[active] = candidate
        return new, None
    # Halve the step until alpha stays positive and the objective does not fall (Newton can
    # overshoot far from the optimum); fall back to a fixed-point step, which never decreases it.
    # A fall within the objective's rounding is no fall: near the optimum a good step gains less.
    if before is None:
        before = _objective(arrays, alpha, shape_minus_one, rate)
    lowest = before - _OBJECTIVE_ROUNDING * abs(before)
    scale = 1.0
    while scale > 1e-6:
        candidate = current - scale * step
        if np.all(candidate > 0):
            new[active] = candidate
            objective = _objective(arrays, new, shape_minus_one, rate)
            if objective >= lowest:
                return new, objective
        scale *= 0.5
    return np.maximum(fixed_point_step(arrays, alpha, shape_minus_one, rate), floor), None


def _objective(arrays, alpha, shape_minus_one, rate) -> float:
    """Log-likelihood plus the Gamma log prior (up to constants)."""
    value = arrays.log_likelihood(alpha)
    if rate:
        value += float(np.sum(shape_minus_one * np.log(alpha) - rate * alpha))
    return value
