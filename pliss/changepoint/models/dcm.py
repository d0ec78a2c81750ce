"""DCM (multivariate Polya) segments with an online, regularised parameter, as PLISS uses them.

Each segment's histograms are i.i.d. DCM with a parameter ``alpha`` of its own (eq. 9-12 of the
PLISS paper). A new segment starts at the prior ``alpha0``; after every histogram the segment's
``alpha`` takes ``n_iter`` steps of Minka's fixed point (eq. 13), warm-started from its previous
value, on the segment's sufficient statistics (per-word histograms of counts, see
:mod:`pliss.changepoint.polya`), so an update costs the same whatever the segment's length.

Regularisation
--------------
The plain maximum-likelihood ``alpha`` of one or two histograms is degenerate (words not yet
seen get ``alpha_w -> 0`` and any later histogram containing them has probability 0). Each
``alpha_w`` therefore has a Gamma prior with mode ``alpha0_w``: shape ``1 + tau alpha0_w`` and
rate ``tau``, which turns eq. 13 into the MAP fixed point::

    alpha_w <- (alpha_w S_w + tau alpha0_w) / (S + tau)

with ``S_w = sum_d [psi(n_dw + alpha_w) - psi(alpha_w)]`` and ``S = sum_d [psi(n_d + A) - psi(A)]``.
``tau = prior_strength * mean_d [psi(n_d + A0) - psi(A0)]``: the prior weighs as much as
``prior_strength`` histograms, so a one-frame segment sits between ``alpha0`` and its data and
a long one is dominated by its data.

One fixed-point step a histogram (``n_iter``, and fewer refits past ``refit_window``) leaves
a young segment's ``alpha`` short of its MAP: measured on 64 words of precision 146 and 500
counts a frame, the held-out log-likelihood a frame is 2.9, 3.7 and 1.3 nats below the MAP's
after 1, 5 and 20 frames (0.2-0.4 with five steps), and 0.3 after 100 (0.05 refitting every
frame). The novelty test's thresholds are calibrated for the same estimator, so the test's
level holds; the predictive of a young segment is what it costs.

The filter scores a frame under the segment's ``alpha`` before the frame (the paper's eq. 5)
with the hazard (eq. 6); the paper's Algorithm 1, as worded, learns ``alpha_t`` from ``y_t``
before weighing ``y_t`` and leaves the hazard out of the weights.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pliss.changepoint.gamma_differences import digamma_difference, lgamma_difference
from pliss.changepoint.models.base import (
    concat_take_fields,
    stack_fields_padded,
    take_fields,
)
from pliss.changepoint.models.dirichlet_multinomial import check_counts
from pliss.changepoint.polya import (
    DEFAULT_CAP,
    PolyaStatistics,
    check_alpha,
    dcm_log_pmf_sparse,
)
from pliss.validation import check_positive


class DCMModel:
    """Observation model of DCM segments with online regularised ``alpha``.

    Parameters
    ----------
    alpha0 : (W,) float > 0
        Prior parameter, the ``alpha`` of a new segment (PLISS learns it from a sample of
        unlabeled histograms).
    prior_strength : float
        Weight of the prior in histograms (see the module docstring). Default 1.
    n_iter : int
        Fixed-point steps per histogram. Default 1 (the paper updates ``alpha`` "after each
        measurement using the iterative rule (13)"; the module docstring measures the cost).
    cap : int
        Counts below ``cap`` are kept as dense exceedance counts, larger ones in an exact
        sparse tail; only speed depends on it.
    refit_window : int or None
        Segments of up to this many histograms refit ``alpha`` after every histogram; a longer
        segment of ``m`` histograms refits every ``m // refit_window`` histograms (one step
        from a warm start each time, so its estimate lags the MAP a little more than with a
        step every histogram), so the cost of a step is dominated by the young hypotheses.
        ``None`` refits every hypothesis at every step.

    Notes
    -----
    Its states' columns of large counts are numbered by the model's own registry, which
    :meth:`compact` renumbers (:attr:`generation` counts the compactions): a filter whose
    model another filter compacted refuses its next sample; give each filter its own model.

    Examples
    --------
    >>> model = DCMModel(alpha0=np.full(4, 0.5))
    >>> state = model.update(model.prior_state(), np.array([5, 0, 0, 1]))
    >>> bool(model.log_predictive(state, np.array([5, 0, 0, 1]))[0]
    ...      > model.log_predictive(model.prior_state(), np.array([5, 0, 0, 1]))[0])
    True
    """

    name = "dcm"

    def __init__(
        self,
        *,
        alpha0,
        prior_strength: float = 1.0,
        n_iter: int = 1,
        cap: int = DEFAULT_CAP,
        refit_window: int | None = 16,
    ):
        self.generation = 0  # compactions so far: states of earlier ones read other pairs
        self.alpha0 = check_alpha(alpha0, "alpha0")
        self.dim = self.alpha0.shape[0]
        self.prior_strength = check_positive(prior_strength, "prior_strength")
        self.n_iter = int(check_positive(n_iter, "n_iter", integer=True))
        self.cap = int(check_positive(cap, "cap", integer=True))
        self.refit_window = (
            None
            if refit_window is None
            else int(check_positive(refit_window, "refit_window", integer=True))
        )
        self._a0_sum = float(self.alpha0.sum())
        # Registries of the distinct totals and of the distinct (word, count >= cap) pairs
        # seen so far; states keep multiplicities per registered column.
        self._total_values: list[int] = []
        self._total_index: dict[int, int] = {}
        self._tail_words: list[int] = []
        self._tail_values: list[int] = []
        self._tail_index: dict[tuple[int, int], int] = {}
        self._prior_rate_values = np.zeros(0)
        self._tail_cache = (np.zeros(0, dtype=int), np.zeros(0))
        self._compacted_width = 0

    def with_cap(self, cap: int) -> DCMModel:
        """The same estimator with a dense part ``cap`` counts wide (a fresh one: registries
        are not shared). The cap never changes a result, only where counts are kept; many
        independent hypotheses share few tail entries, so a wide cap is faster for them."""
        return DCMModel(alpha0=self.alpha0, prior_strength=self.prior_strength,
                        n_iter=self.n_iter, cap=cap, refit_window=self.refit_window)

    def with_prior_strength(self, prior_strength: float) -> DCMModel:
        """The same estimator with the prior weighing ``prior_strength`` frames (a fresh one)."""
        return DCMModel(alpha0=self.alpha0, prior_strength=prior_strength, n_iter=self.n_iter,
                        cap=self.cap, refit_window=self.refit_window)

    def __repr__(self) -> str:
        return (
            f"DCMModel(dim={self.dim}, |alpha0|={self._a0_sum:.4g}, "
            f"prior_strength={self.prior_strength:g}, n_iter={self.n_iter}, cap={self.cap}, "
            f"refit_window={self.refit_window})"
        )

    def check_sample(self, x: Any) -> np.ndarray:
        """One sample ``x`` checked for this model (shape, values), as an array; a bad one is
        a :class:`~pliss.errors.PlissInputError` naming what was expected."""
        return check_counts(x, self.dim)

    def prior_state(self) -> dict:
        """The statistic of an empty segment, stacked with one hypothesis."""
        return {
            "alpha": self.alpha0[None, :].copy(),
            "exceed": np.zeros((1, self.dim, self.cap), dtype=np.float32),
            "n_docs": np.zeros(1),
            "totals": np.zeros((1, len(self._total_values))),
            "tail": np.zeros((1, len(self._tail_values))),
        }

    def log_predictive(self, state: dict, x: np.ndarray) -> np.ndarray:
        """``(N,)`` natural-log predictive density (mass, for counts) of the next sample ``x``
        under each of the state's ``N`` stacked hypotheses."""
        return dcm_log_pmf_sparse(x, state["alpha"])

    def update(self, state: dict, x: np.ndarray) -> dict:
        """Absorb ``x``: one ``(W,)`` histogram for every hypothesis, or ``(N, W)``, one each."""
        return self._update(state, x, in_place=False)

    def update_in_place(self, state: dict, x: np.ndarray) -> dict:
        """:meth:`update` that may overwrite ``state``'s arrays (the caller gives ``state``
        up): the filters call it on the states they have just gathered, which saves a copy of
        the ``(N, W, cap)`` exceedance counts a step. The result is the same."""
        return self._update(state, x, in_place=True)

    def _update(self, state: dict, x: np.ndarray, in_place: bool) -> dict:
        rows = x if x.ndim == 2 else x[None, :]
        total_cols = [self._register_total(int(n)) for n in rows.sum(axis=1)]
        big = np.argwhere(rows >= self.cap)
        tail_cols = [self._register_tail(int(w), int(rows[r, w])) for r, w in big]
        totals = _pad_columns(state["totals"], len(self._total_values))
        tail = _pad_columns(state["tail"], len(self._tail_values))
        if x.ndim == 2:
            totals[np.arange(rows.shape[0]), total_cols] += 1.0
            if tail_cols:
                np.add.at(tail, (big[:, 0], tail_cols), 1.0)
        else:
            totals[:, total_cols[0]] += 1.0
            if tail_cols:
                tail[:, tail_cols] += 1.0
        # Exceedance counts are whole numbers: float32 holds them exactly and halves the traffic.
        hits = rows[:, :, None] > np.arange(self.cap)[None, None, :]
        if in_place:
            exceed = state["exceed"]
            exceed += hits
        else:
            exceed = state["exceed"] + hits
        new = {"exceed": exceed, "n_docs": state["n_docs"] + 1.0, "totals": totals, "tail": tail}
        alpha = state["alpha"] if in_place else state["alpha"].copy()
        for part in _row_blocks(self.refit_rows(new["n_docs"])):
            subset = {key: new[key][part] for key in ("exceed", "n_docs", "totals", "tail")}
            current = alpha[part]
            for _ in range(self.n_iter):
                current = self._fixed_point(subset, current)
            alpha[part] = current
        new["alpha"] = alpha
        return new

    def refit_rows(self, n_docs: np.ndarray) -> np.ndarray:
        """Indices of the hypotheses, with ``n_docs`` ``(N,)`` histograms each after an
        update, whose ``alpha`` that update refits (``refit_window``), ascending (an
        update reads their leading run in place, :func:`_row_blocks`)."""
        if self.refit_window is None:
            return np.arange(n_docs.shape[0])
        period = np.maximum(n_docs // self.refit_window, 1)
        return np.flatnonzero((n_docs <= self.refit_window) | (n_docs % period == 0))

    def segment_log_likelihood(self, state: dict, index: int, alphas: np.ndarray) -> np.ndarray:
        """``sum_d log P(y_d | alpha_l)`` over hypothesis ``index``'s histograms, per row of
        ``alphas`` ``(L, W)``, without the multinomial coefficients (they cancel in every
        likelihood ratio); from the sufficient statistics alone. Returns ``(L,)``."""
        j = np.arange(self.cap)
        per_word = (state["exceed"][index][None] * np.log(alphas[:, :, None] + j)).sum(axis=(1, 2))
        tail = np.broadcast_to(state["tail"][index], (alphas.shape[0], state["tail"].shape[1]))
        per_word = per_word + self._tail_sum(tail, alphas, -1).sum(axis=1)
        mult = state["totals"][index]
        used = np.flatnonzero(mult)
        totals = np.asarray(self._total_values, dtype=float)[used]
        a_sum = alphas.sum(axis=1)[:, None]
        total = (mult[used] * lgamma_difference(a_sum, totals)).sum(axis=1)
        return per_word - total

    def segment_log_likelihoods(self, state: dict, alphas: np.ndarray) -> np.ndarray:
        """Like :meth:`segment_log_likelihood` for every hypothesis at once: hypothesis ``n``
        under ``alphas[n]`` (``(N, W)``) or all under one ``(W,)``. Returns ``(N,)``."""
        alphas = np.broadcast_to(alphas, state["alpha"].shape)
        j = np.arange(self.cap)
        per_word = (state["exceed"] * np.log(alphas[:, :, None] + j)).sum(axis=(1, 2))
        per_word = per_word + self._tail_sum(state["tail"], alphas, -1).sum(axis=1)
        totals = np.asarray(self._total_values, dtype=float)
        a_sum = alphas.sum(axis=1)[:, None]
        total = (state["totals"] * lgamma_difference(a_sum, totals[None, :])).sum(1)
        return per_word - total

    def prior_rate_per_frame(self, stats: PolyaStatistics) -> float:
        """``mean_d [psi(n_d + A0) - psi(A0)]`` over the non-empty histograms of ``stats``: the
        Gamma prior's rate that one frame's worth of ``alpha0`` contributes (0 without
        frames)."""
        totals, mult = stats._total_arrays() if stats.totals else (np.zeros(0), np.zeros(0))
        filled = totals > 0  # an empty histogram holds none of it
        if not filled.any():
            return 0.0
        return float((mult[filled] * digamma_difference(self._a0_sum, totals[filled])).sum()
                     / mult[filled].sum())

    def statistics(self, state: dict, index: int) -> PolyaStatistics:
        """Hypothesis ``index``'s sufficient statistics as a :class:`PolyaStatistics` (for a
        batch fit; its ``log_coefficient`` is not tracked and left 0)."""
        stats = PolyaStatistics(
            dim=self.dim,
            cap=self.cap,
            n_docs=int(state["n_docs"][index]),
            exceed=state["exceed"][index].astype(np.float64),
        )
        for col in np.flatnonzero(state["tail"][index]):
            key = (self._tail_words[col], self._tail_values[col])
            stats.tail[key] = int(state["tail"][index, col])
        for col in np.flatnonzero(state["totals"][index]):
            stats.totals[self._total_values[col]] = int(state["totals"][index, col])
        return stats

    def concat(self, first: dict, second: dict) -> dict:
        """The two states stacked along the hypothesis axis, ``first``'s rows first."""
        return stack_fields_padded(first, second, _REGISTERED)

    def take(self, state: dict, indices: np.ndarray) -> dict:
        """The hypotheses at ``indices`` ``(K,)`` int, in that order."""
        return take_fields(state, indices)

    def concat_take(self, first: dict, second: dict, indices: np.ndarray | None) -> dict:
        """``take(concat(first, second), indices)`` (all rows for None) in one copy."""
        return concat_take_fields(first, second, indices, padded=_REGISTERED)

    # -- internals ---------------------------------------------------------------------------
    def _tail_sum(self, tail: np.ndarray, alpha: np.ndarray, order: int) -> np.ndarray:
        """Per-hypothesis, per-word sum over the tail of ``f(k + a_w) - f(cap + a_w)``, with
        ``f`` lgamma (order -1) or digamma (0), touching only the non-zero multiplicities.

        ``tail`` is ``(N, P)``, ``alpha`` ``(N, W)``; returns ``(N, W)``.
        """
        out = np.zeros(alpha.shape)
        rows, cols = np.nonzero(tail)
        if rows.size == 0:
            return out
        words, values = self._tail_arrays()
        words, values = words[cols], values[cols]
        a = alpha[rows, words]
        f = lgamma_difference if order == -1 else digamma_difference
        weights = tail[rows, cols] * f(self.cap + a, values - self.cap)
        flat = np.bincount(rows * alpha.shape[1] + words, weights=weights, minlength=out.size)
        return flat.reshape(out.shape)

    def compaction_due(self) -> bool:
        """Whether the tail registry has grown past twice its width after the last
        :meth:`compact` (and past ``COMPACT_WIDTH``): every state carries a column per
        registered pair, so a long stream would otherwise slow every step."""
        return len(self._tail_values) > max(COMPACT_WIDTH, 2 * self._compacted_width)

    def compact(self, states: list[dict]) -> list[dict]:
        """Forget the tail registry's pairs no state of ``states`` holds; return the states
        with their ``tail`` columns renumbered so (the other fields shared).

        ``states`` must be every state of this model still in use (a filter's hypotheses,
        rows a caller keeps, and none of the prior's, which holds nothing): a state left out
        would read other pairs in its columns. The kept pairs keep their order, so the
        results are those without compaction to rounding (a pair registered again after it
        was forgotten takes a later column: about 1e-12 relative).
        """
        width = len(self._tail_values)
        live = np.zeros(width, dtype=bool)
        for state in states:
            tail = state["tail"]
            live[: tail.shape[1]] |= (tail != 0).any(axis=0)
        keep = np.flatnonzero(live)
        self._tail_words = [self._tail_words[k] for k in keep]
        self._tail_values = [self._tail_values[k] for k in keep]
        self._tail_index = {(w, v): k for k, (w, v) in
                            enumerate(zip(self._tail_words, self._tail_values, strict=True))}
        self._tail_cache = (np.zeros(0, dtype=int), np.zeros(0))
        self._compacted_width = keep.size
        self.generation += 1
        return [{**state, "tail": state["tail"][:, keep[keep < state["tail"].shape[1]]]}
                for state in states]

    def _register_total(self, total: int) -> int:
        if total not in self._total_index:
            self._total_index[total] = len(self._total_values)
            self._total_values.append(total)
        return self._total_index[total]

    def _register_tail(self, word: int, count: int) -> int:
        key = (word, count)
        if key not in self._tail_index:
            self._tail_index[key] = len(self._tail_values)
            self._tail_words.append(word)
            self._tail_values.append(count)
        return self._tail_index[key]

    def _tail_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The tail registry's words (int) and counts (float) as arrays, kept as it grows."""
        if self._tail_cache[0].shape[0] < len(self._tail_words):
            self._tail_cache = (np.asarray(self._tail_words),
                                np.asarray(self._tail_values, dtype=float))
        return self._tail_cache

    def _prior_rates(self) -> np.ndarray:
        """``psi(n + A0) - psi(A0)`` for every registered total ``n`` (the registry only
        grows, so the values are kept and extended)."""
        if self._prior_rate_values.shape[0] < len(self._total_values):
            self._prior_rate_values = digamma_difference(
                self._a0_sum, np.asarray(self._total_values, dtype=float))
        return self._prior_rate_values

    def _fixed_point(self, state: dict, alpha: np.ndarray) -> np.ndarray:
        """One regularised fixed-point step for every hypothesis; ``alpha`` is ``(N, W)``."""
        j = np.arange(self.cap, dtype=np.float32)
        ratios = alpha.astype(np.float32)[:, :, None] + j
        np.divide(state["exceed"], ratios, out=ratios)  # in place: one float32 temporary fewer
        # Summed in float64 as a product with ones (a float64 copy, four times faster than a
        # casting sum) and the same to the bit while float64 holds the sum exactly, whatever
        # the order: while (e_max - e_min) + 24 + log2(cap) <= 53 for the terms' binary
        # exponents, terms within about 2**25 of each other at cap 16 (2**23 at cap 64).
        numerator = ratios.astype(np.float64) @ np.ones(self.cap)
        numerator += self._tail_sum(state["tail"], alpha, 0)
        totals_values = np.asarray(self._total_values, dtype=float)
        mult = state["totals"]
        a_sum = alpha.sum(axis=1)
        denominator = (
            mult * digamma_difference(a_sum[:, None], totals_values[None, :])
        ).sum(axis=1)
        per_doc_prior = (mult * self._prior_rates()[None, :]).sum(axis=1)
        docs = state["n_docs"]
        if 0 in self._total_index:  # an empty histogram is no frame's worth of the prior
            docs = docs - state["totals"][:, self._total_index[0]]
        tau = self.prior_strength * per_doc_prior / np.maximum(docs, 1.0)
        scale = denominator + tau
        empty = scale <= 0  # only all-zero histograms so far: nothing to learn from
        new = (alpha * numerator + tau[:, None] * self.alpha0[None, :]) / np.where(
            empty, 1.0, scale
        )[:, None]
        return np.where(empty[:, None], alpha, new)


_REGISTERED = ("totals", "tail")  # columns of the registries, which grow as values arrive

COMPACT_WIDTH = 4096
"""Registered tail pairs below which :meth:`DCMModel.compaction_due` never asks to compact
(a few hundred frames of 2,000 counts over 1,024 words register as many)."""


def _row_blocks(rows: np.ndarray) -> list:
    """``rows`` (strictly ascending indices) as a slice of the leading ``0, 1, ..., k - 1`` and an
    index array of the rest: a filter's young hypotheses come first, so most of the rows a
    step refits are read in place rather than copied."""
    lead = int(np.searchsorted(rows - np.arange(rows.size), 1))
    blocks = [slice(0, lead)] if lead else []
    if lead < rows.size:
        blocks.append(rows[lead:])
    return blocks


def _pad_columns(array: np.ndarray, width: int) -> np.ndarray:
    if array.shape[1] == width:
        return array.copy()
    out = np.zeros((array.shape[0], width))
    out[:, : array.shape[1]] = array
    return out
