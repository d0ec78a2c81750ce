"""An empirical level for the novelty test: its decision on held-out training visits.

The bootstrap null of :mod:`pliss.places.novelty` draws segments from the place models. Real
visits of a trained room are not such draws (their frames share a view, and their features
are not a DCM's counts), and the test rejects them far more often than its significance
(``benchmarks/null_level.py``). The training data hold real visits: one unit of them is held
out, the models of its labels are re-fitted to the rest, and the labeler's segment estimator
runs over windows of the held-out frames, each window tested against every model as the
labeler tests a segment. A unit is one group (for instance one home, as in leave-one-home-out
categorization) when some label's frames come from several groups, and one visit (a run of a
label in one group) otherwise; a label with no frames outside the unit has no model for it,
and its windows are not used.

The labeler makes a new place when every model rejects the segment. With each model's
statistic standardised by its bootstrap null at that length (mean ``mu_l``, standard
deviation ``sd_l``), every model rejects when the smallest standardised statistic exceeds a
common ``q``; the thresholds ``mu_l + q sd_l``, never below the bootstrap's own, make that
decision at the level of the held-out windows when ``q`` is the ``1 - significance``
quantile of their smallest standardised statistic. A known room's frames of a new home often
lie nearer another category's model than their own, so the level is set on the decision, not
on each window's own model.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from pliss.changepoint import DCMModel
from pliss.changepoint.polya import PolyaStatistics, fit_alpha
from pliss.errors import PlissInputError
from pliss.places.frames import check_histograms, run_starts, thin_histograms
from pliss.places.prior import ALPHA_FLOOR

MIN_WINDOWS = 20
"""Held-out windows a segment length needs for its quantile; shorter-lived lengths take the
quantile of the previous length."""


def heldout_units(labels, groups, names) -> list[list[np.ndarray]]:
    """The units held out in turn, each a list of its runs (row indices) of ``names``.

    Units are groups when some label of ``names`` has frames in several groups, and single
    runs otherwise; a stream with fewer than two units gives none (nothing is left to fit).
    """
    labels = np.asarray(labels).astype(str)
    trained = set(names)
    runs = [np.arange(a, b) for a, b in pairwise(run_starts(labels, groups))
            if labels[a] in trained]
    if groups is not None:
        groups = np.asarray(groups)
        if any(len({groups[r[0]] for r in runs if labels[r[0]] == name}) > 1 for name in names):
            by_group: dict = {}
            for run in runs:
                by_group.setdefault(groups[run[0]], []).append(run)
            return list(by_group.values())
    return [[run] for run in runs] if len(runs) > 1 else []


def heldout_statistics(
    histograms,
    labels,
    groups,
    places,
    model: DCMModel,
    *,
    lengths,
    stride: int = 1,
    batch: int = 256,
) -> np.ndarray:
    """The novelty statistic of windows of held-out training frames (module docstring).

    Parameters
    ----------
    histograms : (T, D) int
        The training frames the models were fitted to, in time order.
    labels, groups : (T,)
        Their labels, and where they come from (None: one stream).
    places : PlaceModels
        The models fitted to all of them.
    model : DCMModel
        The labeler's segment estimator.
    lengths : sequence of int
        Segment lengths (frames) at which each window is tested.
    stride : int
        Frames between the starts of consecutive windows of a run.
    batch : int
        Windows scored at once (bounds the memory, not the result).

    Returns
    -------
    (N, M, L) float
        Window ``n``'s statistic after ``lengths[m]`` frames against label ``l``'s model
        re-fitted without the window's unit; NaN where the window's run ends earlier and for
        a label without frames outside the unit.
    """
    # Thinned as the models' training frames were (with a seed of its own).
    histograms = thin_histograms(check_histograms(histograms, dim=places.dim),
                                 places.max_total, 0)
    lengths = sorted(int(m) for m in lengths)
    model = model.with_cap(max(model.cap, 32))  # independent windows: a wide cap
    labels = np.asarray(labels).astype(str)
    out = [np.empty((0, len(lengths), places.n_labels))]
    for unit in heldout_units(labels, groups, places.names):
        held = np.zeros(len(labels), dtype=bool)
        held[np.concatenate(unit)] = True
        alphas = np.full(places.alphas.shape, np.nan)
        for label, name in enumerate(places.names):
            mine = labels == name
            if not (mine & held).any():
                alphas[label] = places.alphas[label]  # the unit never showed it
            elif (mine & ~held).any():
                alphas[label] = fit_alpha(
                    PolyaStatistics.from_histograms(histograms[mine & ~held]), method="newton",
                    alpha_init=places.alphas[label], tol=1e-6, max_iter=200, floor=ALPHA_FLOOR,
                ).alpha
        fitted = ~np.isnan(alphas[:, 0])
        windows = [run[s:s + lengths[-1]] for run in unit
                   if fitted[places.names.index(labels[run[0]])]
                   for s in range(0, max(len(run) - 1, 1), stride)]
        for first in range(0, len(windows), batch):
            out.append(_window_statistics(histograms, windows[first:first + batch], alphas,
                                          model, lengths))
    return np.concatenate(out)


def _window_statistics(histograms, windows, alphas, model, lengths) -> np.ndarray:
    sizes = np.array([len(w) for w in windows])
    state = model.take(model.prior_state(), np.zeros(len(windows), dtype=np.int64))
    out = np.full((len(windows), len(lengths), alphas.shape[0]), np.nan)
    column = 0
    for frame in range(1, min(sizes.max(), lengths[-1]) + 1):
        # A window that has ended repeats its last frame; its later statistics are not kept.
        rows = [w[min(frame, len(w)) - 1] for w in windows]
        state = model.update(state, histograms[rows])
        if frame == lengths[column]:
            own = model.segment_log_likelihoods(state, state["alpha"])
            for label, alpha in enumerate(alphas):
                if not np.isnan(alpha[0]):
                    value = 2.0 * (own - model.segment_log_likelihoods(state, alpha))
                    out[:, column, label] = np.where(sizes >= frame, value, np.nan)
            column += 1
    return out


def level_quantiles(draws, heldout: np.ndarray, significance: float,
                    min_windows: int = MIN_WINDOWS) -> np.ndarray:
    """``(M,)`` quantiles ``q`` of the held-out windows' smallest standardised statistic
    (module docstring).

    Parameters
    ----------
    draws : list of (R, M) float
        Per label, the bootstrap null's draws (:func:`pliss.places.bootstrap.null_statistics`).
    heldout : (N, M, L) float
        :func:`heldout_statistics`.
    significance : float
    min_windows : int
        Held-out windows a length needs for its quantile.

    Returns
    -------
    (M,) float
        NaN up to the first length with ``min_windows`` windows.

    Raises
    ------
    PlissInputError
        When no window was held out (every label seen in one visit).
    """
    if not len(heldout):
        raise PlissInputError("heldout (--heldout-null): no label has two visits (or groups) of "
                              "training frames, one to hold out and one to fit")
    mean = np.stack([d.mean(axis=0) for d in draws], axis=-1)  # (M, L)
    spread = np.stack([np.maximum(d.std(axis=0), 1e-12) for d in draws], axis=-1)
    scores = (heldout - mean) / spread
    # NaN (a window already over, a label without a model) never decides; inf: none tested.
    smallest = np.where(np.isnan(scores), np.inf, scores).min(axis=2)
    out = np.full(smallest.shape[1], np.nan)
    for column in range(smallest.shape[1]):
        values = smallest[:, column][np.isfinite(smallest[:, column])]
        if values.size >= min_windows:
            out[column] = np.quantile(values, 1.0 - significance)
        elif column:
            out[column] = out[column - 1]
    return out
