"""The parametric bootstrap behind the novelty test's thresholds (:mod:`pliss.places.novelty`).

Bootstrap segments are drawn from a place model and run through the labeler's own online
segment estimator (:class:`pliss.changepoint.DCMModel`); the statistic's quantiles over them
are the thresholds. The estimator's state suits a filter whose hypotheses share their frames:
its sufficient statistics are exceedance counts ``(N, W, cap)`` plus a registry of the
``(word, count >= cap)`` pairs seen. Independent replicates share no frames, and at a few
counts per word most of that dense array is zero. :class:`ReplicateSegments` runs the same
estimator (the same regularised fixed point, the same refit schedule) on a layout of its own:
all frames are drawn before the run, and each ``(replicate, word)`` pair keeps exceedance
counts only up to the largest count it will see, pairs grouped by that width. Its results
equal :class:`DCMModel`'s to rounding (tested) at a fraction of the arithmetic.
"""

from __future__ import annotations

import numpy as np

from pliss.changepoint import DCMModel
from pliss.changepoint.gamma_differences import digamma_difference, lgamma_difference
from pliss.changepoint.polya import PolyaStatistics, fit_alpha
from pliss.errors import PlissInputError
from pliss.places.frames import check_max_total
from pliss.validation import SeedLike, as_generator, check_positive

DEFAULT_LENGTHS = (1, 2, 3, 4, 6, 8, 12, 16, 24, 32)

MAX_BOOTSTRAP_BYTES = 4 * 2**30
"""Memory one calibration's bootstrap may take: at 1,024 words and 2,000 counts a frame, about
9,800 replicates (``check_replicates``)."""

REFIT_BUDGET = 10_240
"""Training frames the re-fits of one calibration inside a run draw in all (``refit_budget``):
the 40 re-fits of a place learnt from up to 256 frames, fewer for a larger place (whose re-fits
lie nearer each other), never fewer than ``MIN_REFITS``. A calibration's stall grows with a
place's frames a tenth as fast as with 40 re-fits (5.3 against 26.1 s at 3,000 frames, side
by side); the thresholds lie about as far from the 40 re-fits' as those of two seeds apart
(72 against 59 nats at 3,000 frames; ``benchmarks/calibration.py``)."""

MIN_REFITS = 4
"""Fewest re-fits of a calibration's null within ``REFIT_BUDGET``."""

_WIDTH_RATIO = 1.25  # between the exceedance widths pairs are grouped by


def simulate_dcm(alpha: np.ndarray, n_docs: int, total: int, rng: np.random.Generator):
    """``(n_docs, W)`` histograms of ``total`` counts each drawn from ``DCM(alpha)``;
    ``alpha`` is ``(W,)`` (shared) or ``(n_docs, W)`` (one per histogram)."""
    theta = rng.gamma(np.broadcast_to(alpha, (n_docs, alpha.shape[-1])))
    theta /= theta.sum(axis=1, keepdims=True)
    return rng.multinomial(total, theta)


def view_precision(precision: float, view_concentration: float | None) -> float:
    """Precision ``s_v`` of the views of a place of precision ``s`` whose frames scatter
    around their view with precision ``c`` (:mod:`pliss.places.novelty`); ``inf`` when ``c``
    is None or ``c <= s`` (every segment shows the mean view)."""
    if view_concentration is None or view_concentration <= precision:
        return np.inf
    share = precision / (precision + 1.0) * (view_concentration + 1.0) / view_concentration
    return share / (1.0 - share)


def segment_parameters(
    alpha: np.ndarray, n_segments: int, view_concentration: float | None, rng
) -> np.ndarray:
    """``(n_segments, W)``: the DCM parameter of each bootstrap segment's frames, ``c theta``
    with one view ``theta ~ Dir(s_v m)`` per segment; ``alpha`` itself when the frames are
    independent."""
    precision = float(alpha.sum())
    views = view_precision(precision, view_concentration)
    if np.isinf(views):
        return np.broadcast_to(alpha, (n_segments, alpha.shape[0]))
    theta = rng.gamma(np.broadcast_to(alpha * (views / precision), (n_segments, alpha.shape[0])))
    theta /= theta.sum(axis=1, keepdims=True)
    # The floor keeps words a view lacks drawable (a zero gamma shape is not).
    return np.maximum(view_concentration * theta, 1e-6)


def training_draws(alpha, frames: int, visits, view_concentration, total: int,
                   rng: np.random.Generator):
    """A fresh training set of ``frames`` histograms of place ``alpha``: ``visits`` views of
    it, each shown by an equal share of the frames (independent frames when either is None)."""
    if view_concentration is None or not visits:
        return simulate_dcm(alpha, frames, total, rng)
    views = segment_parameters(alpha, min(int(visits), frames), view_concentration, rng)
    sizes = [len(part) for part in np.array_split(np.arange(frames), views.shape[0])]
    return simulate_dcm(np.repeat(views, sizes, axis=0), frames, total, rng)


def null_statistics(
    alpha: np.ndarray,
    model: DCMModel,
    *,
    total: int,
    lengths=DEFAULT_LENGTHS,
    replicates: int = 500,
    training_frames: int | None = None,
    refits: int = 40,
    view_concentration: float | None = None,
    training_visits: int | None = None,
    refit_prior: tuple[np.ndarray, float] | None = None,
    refit_budget: int | None = None,
    rng: SeedLike = None,
) -> np.ndarray:
    """Draws of the statistic under the null: the segment's frames come from place ``alpha``.

    With ``training_frames``, each segment is tested against a model re-fitted to that many
    fresh histograms from ``alpha`` (``refits`` distinct fits), as the real test is: by
    maximum likelihood, or with ``refit_prior`` ``(prior_alpha, prior_strength)`` by the
    regularised fit a place discovered on a few frames gets (:func:`fit_alpha`). With
    ``view_concentration``, a segment's frames share one view (:mod:`pliss.places.novelty`);
    without, they are independent draws from ``DCM(alpha)``. With both and
    ``training_visits``, a re-fit's training histograms show that many views, as the model's
    own did. With ``refit_budget``, fewer re-fits of a large place, as many as
    fit in that many training frames in all (:func:`refit_plan`).

    Returns
    -------
    (replicates, len(lengths)) float
        Column ``k`` holds the statistic after ``lengths[k]`` frames.
    """
    rng = as_generator(rng)
    lengths = sorted(int(m) for m in lengths)
    replicates = check_replicates(replicates, alpha.shape[0], total, lengths[-1])
    if training_frames:
        refits = refit_plan(training_frames, refits, refit_budget)
        fits = np.array(
            [
                fit_alpha(
                    PolyaStatistics.from_histograms(training_draws(
                        alpha, training_frames, training_visits, view_concentration, total, rng
                    )),
                    method="newton",
                    alpha_init=alpha,
                    prior_alpha=None if refit_prior is None else refit_prior[0],
                    prior_strength=0.0 if refit_prior is None else float(refit_prior[1]),
                    tol=1e-6,
                    max_iter=200,
                    floor=1e-3,
                ).alpha
                for _ in range(refits)
            ]
        )
        tested = fits[np.arange(replicates) % refits]
    else:
        tested = np.broadcast_to(alpha, (replicates, alpha.shape[0]))
    parameters = segment_parameters(alpha, replicates, view_concentration, rng)
    dtype = np.min_scalar_type(total)  # counts never exceed the total: a compact layout
    frames = np.stack([simulate_dcm(parameters, replicates, total, rng).astype(dtype)
                       for _ in range(lengths[-1])], axis=1)
    own, against = ReplicateSegments(frames, model).log_likelihoods(lengths, tested)
    return 2.0 * (own - against)


def refit_plan(training_frames: int, refits: int, budget: int | None) -> int:
    """The re-fits of ``training_frames`` frames each that fit in ``budget`` frames in all
    (``REFIT_BUDGET``): ``refits`` while they fit, fewer for a larger place, at least
    ``MIN_REFITS``; ``refits`` without a budget."""
    if budget is None:
        return refits
    budget = int(check_positive(budget, "refit_budget", integer=True))
    return min(refits, max(MIN_REFITS, budget // training_frames))


def check_replicates(replicates, dim: int, total: int | None,
                     length: int = DEFAULT_LENGTHS[-1], name: str = "replicates",
                     total_name: str = "total") -> int:
    """``replicates`` (argument ``name``) as an int, refused unless positive and unless one
    calibration's bootstrap over that many segments of ``length`` frames of ``dim`` words of
    ``total`` counts (4 bytes a count when None; argument ``total_name``, a whole number)
    fits in ``MAX_BOOTSTRAP_BYTES``."""
    replicates = int(check_positive(replicates, name, integer=True))
    total = check_max_total(total, total_name)  # counts a frame, whole
    itemsize = 4 if total is None else np.min_scalar_type(total).itemsize
    # The draws twice (stacked from a list) and the log tables of their counts (measured:
    # about 300 bytes a word at 2,000 counts a frame).
    per_replicate = dim * (2 * length * itemsize + 300)
    if replicates * per_replicate > MAX_BOOTSTRAP_BYTES:
        raise PlissInputError(
            f"{name} (--replicates, --calibration-replicates): {replicates:,} bootstrap "
            f"segments of {length} frames of {dim:,} words need about "
            f"{replicates * per_replicate / 2**30:.3g} GiB; expected at most "
            f"{MAX_BOOTSTRAP_BYTES // per_replicate:,} ({MAX_BOOTSTRAP_BYTES / 2**30:g} GiB)")
    return replicates


class ReplicateSegments:
    """The online segment estimator of ``model`` run over independent replicate segments.

    Parameters
    ----------
    frames : (R, T, W) int
        Replicate ``r``'s ``T`` histograms in order.
    model : DCMModel
        The estimator to run: its ``alpha0``, ``prior_strength``, ``n_iter`` and refit
        schedule.
    """

    def __init__(self, frames: np.ndarray, model: DCMModel):
        self.frames = np.asarray(frames)
        self.model = model
        n_replicates, _, dim = self.frames.shape
        peaks = self.frames.max(axis=1).ravel()  # (R * W,) the largest count of each pair
        ladder = np.unique(np.ceil(_WIDTH_RATIO ** np.arange(
            np.log(max(int(peaks.max()), 1)) / np.log(_WIDTH_RATIO) + 2)).astype(np.int64))
        width = ladder[np.searchsorted(ladder, peaks)]
        # Pairs whose word never appears hold nothing: they are left out.
        self.groups = []
        for value in np.unique(width[peaks > 0]):
            pairs = np.flatnonzero((width == value) & (peaks > 0))
            self.groups.append((pairs, np.arange(value), pairs // dim))
        self.shape = (n_replicates, dim)

    def log_likelihoods(self, lengths, tested: np.ndarray):
        """Each replicate's segment log-likelihood after each of ``lengths`` frames under its
        own online estimate and under ``tested`` (``(R, W)``), without the multinomial
        coefficients (they cancel in the statistic), as
        :meth:`DCMModel.segment_log_likelihoods`.

        Returns
        -------
        own, tested : (R, M) float each
        """
        model = self.model
        totals = self.frames[:, 0].sum(axis=1).astype(float)
        frame_totals = self.frames.sum(axis=2)
        if np.any(frame_totals != totals[:, None]):
            raise PlissInputError(
                "frames: expected every frame of a replicate to hold one total (the bootstrap "
                f"draws them so), got totals from {frame_totals.min()} to {frame_totals.max()}")
        # Exceedance counts never pass the segment's length: a compact integer layout.
        count_type = np.min_scalar_type(max(lengths))
        exceed = [np.zeros((pairs.size, levels.size), count_type) for pairs, levels, _ in
                  self.groups]
        tested_logs, tested_sums = self._logs(tested), tested.sum(axis=1)
        # tau: the prior weighs prior_strength frames' worth of alpha0 (DCMModel's docstring).
        tau = model.prior_strength * digamma_difference(float(model.alpha0.sum()), totals)
        alpha = np.broadcast_to(model.alpha0, self.shape).copy()
        own = np.empty((self.shape[0], len(lengths)))
        against = np.empty_like(own)
        for t in range(1, max(lengths) + 1):
            counts = self.frames[:, t - 1].reshape(-1)
            for (pairs, levels, _), block in zip(self.groups, exceed, strict=True):
                block += counts[pairs][:, None] > levels
            if model.refit_rows(np.array([float(t)])).size:
                for _ in range(model.n_iter):
                    alpha = self._fixed_point(alpha, exceed, t, totals, tau)
            if t in lengths:
                column = lengths.index(t)
                own[:, column] = self._log_likelihood(exceed, self._logs(alpha),
                                                      alpha.sum(axis=1), t, totals)
                against[:, column] = self._log_likelihood(exceed, tested_logs, tested_sums,
                                                          t, totals)
        return own, against

    def _logs(self, alpha: np.ndarray) -> list[np.ndarray]:
        """``log(alpha_rw + j)`` of every group's pairs and levels; ``alpha`` is ``(R, W)``."""
        flat = alpha.reshape(-1)
        return [np.log(flat[pairs][:, None] + levels) for pairs, levels, _ in self.groups]

    def _fixed_point(self, alpha, exceed, n_docs, totals, tau) -> np.ndarray:
        flat = alpha.reshape(-1)
        numerator = np.zeros(flat.size)
        for (pairs, levels, _), block in zip(self.groups, exceed, strict=True):
            numerator[pairs] = np.einsum("ij,ij->i", block,
                                         np.reciprocal(flat[pairs][:, None] + levels))
        denominator = n_docs * digamma_difference(alpha.sum(axis=1), totals)
        numerator = numerator.reshape(alpha.shape)
        return (alpha * numerator + tau[:, None] * self.model.alpha0) / (denominator
                                                                         + tau)[:, None]

    def _log_likelihood(self, exceed, logs, sums, n_docs, totals) -> np.ndarray:
        """``(R,)``: ``sum_d log P(y_d | alpha)`` from the exceedance counts, ``logs`` of
        :meth:`_logs` and ``sums`` ``(R,)`` the precisions of ``alpha``."""
        per_word = np.zeros(self.shape[0])
        for (_, _, rows), block, log in zip(self.groups, exceed, logs, strict=True):
            per_word += np.bincount(rows, np.einsum("ij,ij->i", block, log),
                                    minlength=self.shape[0])
        return per_word - n_docs * lgamma_difference(sums, totals)
