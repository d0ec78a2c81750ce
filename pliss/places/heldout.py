"""An empirical level for the novelty test: its statistic on held-out training visits.

The bootstrap null of :mod:`pliss.places.novelty` draws segments from the place models. Real
visits of a trained room are not such draws (their frames share a view, and their features
are not a DCM's counts), and the test rejects them far more often than its significance
(``benchmarks/null_level.py``). The training data hold real visits: for each label, one unit
of its frames is held out, the label's model is re-fitted to the rest, and the labeler's
segment estimator runs over windows of the held-out frames, each window tested against the
re-fitted model as the labeler tests a segment. A unit is one group (for instance one home)
when the label's frames come from several, as in leave-one-home-out categorization, and one
visit (a run of the label in one group) otherwise.

Each window's statistic at each segment length, standardised by the bootstrap null of the
label's full model (its mean ``mu_l`` and standard deviation ``sd_l`` at that length), is a
draw of an empirical null in units the labels share. Its ``1 - significance`` quantile
``q``, pooled over labels, sets the thresholds ``mu_l + q sd_l``, never below the
bootstrap's own: real visits vary at least as much as draws of the model. The level is then
that of a test that meets a new visit of a trained room as the held-out windows met their
re-fitted model: a new home for a category trained on other homes, a new visit for a room.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from pliss.changepoint import DCMModel
from pliss.changepoint.polya import PolyaStatistics, fit_alpha
from pliss.errors import PlissInputError
from pliss.places.frames import check_histograms, run_starts
from pliss.places.models import ALPHA_FLOOR, thin_histograms

MIN_WINDOWS = 20
"""Held-out windows a segment length needs for its quantile; shorter-lived lengths take the
quantile of the previous length."""


def heldout_units(labels, groups, names) -> list[list[list[np.ndarray]]]:
    """The units held out for each of ``names``: each unit a list of its runs (row indices).

    A label whose frames come from several groups holds out one group at a time, any other
    one visit (run) at a time; a label with a single unit has none (nothing is left to fit).
    """
    labels = np.asarray(labels).astype(str)
    starts = run_starts(labels, groups)
    groups = None if groups is None else np.asarray(groups)
    out = []
    for name in names:
        runs = [np.arange(a, b) for a, b in pairwise(starts) if labels[a] == name]
        if groups is not None and len({groups[run[0]] for run in runs}) > 1:
            by_group: dict = {}
            for run in runs:
                by_group.setdefault(groups[run[0]], []).append(run)
            units = list(by_group.values())
        else:
            units = [[run] for run in runs]
        out.append(units if len(units) > 1 else [])
    return out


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
) -> list[np.ndarray]:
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

    Returns
    -------
    list of (n_l, M) float
        Per label, one row per window: the statistic at each of ``lengths``, NaN where the
        window's run ends earlier.
    """
    # Thinned as the models' training frames were (with a seed of its own).
    histograms = thin_histograms(check_histograms(histograms, dim=places.dim),
                                 places.max_total, 0)
    lengths = sorted(int(m) for m in lengths)
    # A wide cap is faster for many independent windows (the cap never changes the result).
    model = DCMModel(alpha0=model.alpha0, prior_strength=model.prior_strength,
                     n_iter=model.n_iter, cap=max(model.cap, 32))
    labels = np.asarray(labels).astype(str)
    out = []
    for label, units in enumerate(heldout_units(labels, groups, places.names)):
        rows = []
        mine = labels == places.names[label]
        for unit in units:
            kept = mine.copy()
            kept[np.concatenate(unit)] = False
            fit = fit_alpha(PolyaStatistics.from_histograms(histograms[kept]), method="newton",
                            alpha_init=places.alphas[label], tol=1e-6, max_iter=200,
                            floor=ALPHA_FLOOR)
            windows = [run[s:s + lengths[-1]] for run in unit
                       for s in range(0, max(len(run) - 1, 1), stride)]
            for first in range(0, len(windows), batch):
                rows.append(_window_statistics(histograms, windows[first:first + batch],
                                               fit.alpha, model, lengths))
        out.append(np.vstack(rows) if rows else np.empty((0, len(lengths))))
    return out


def _window_statistics(histograms, windows, alpha, model, lengths) -> np.ndarray:
    sizes = np.array([len(w) for w in windows])
    state = model.take(model.prior_state(), np.zeros(len(windows), dtype=np.int64))
    out = np.full((len(windows), len(lengths)), np.nan)
    column = 0
    for frame in range(1, min(sizes.max(), lengths[-1]) + 1):
        # A window that has ended repeats its last frame; its later statistics are not kept.
        rows = [w[min(frame, len(w)) - 1] for w in windows]
        state = model.update(state, histograms[rows])
        if frame == lengths[column]:
            own = model.segment_log_likelihoods(state, state["alpha"])
            value = 2.0 * (own - model.segment_log_likelihoods(state, alpha))
            out[:, column] = np.where(sizes >= frame, value, np.nan)
            column += 1
    return out


def level_quantiles(draws, heldout, significance: float,
                    min_windows: int = MIN_WINDOWS) -> np.ndarray:
    """``(M,)`` quantiles ``q`` of the standardised held-out statistics (module docstring).

    Parameters
    ----------
    draws : list of (R, M) float
        Per label, the bootstrap null's draws (:func:`pliss.places.novelty.null_statistics`).
    heldout : list of (n_l, M) float
        Per label, :func:`heldout_statistics`.
    significance : float

    Returns
    -------
    (M,) float
        NaN up to the first length with ``min_windows`` windows.

    Raises
    ------
    PlissInputError
        When no label has a unit to hold out (every label seen in one visit).
    """
    scores = [(h - d.mean(axis=0)) / np.maximum(d.std(axis=0), 1e-12)
              for d, h in zip(draws, heldout, strict=True) if len(h)]
    if not scores:
        raise PlissInputError("heldout: no label has two visits (or groups) of training "
                              "frames, one to hold out and one to fit")
    scores = np.vstack(scores)
    out = np.full(scores.shape[1], np.nan)
    for column in range(scores.shape[1]):
        values = scores[:, column][~np.isnan(scores[:, column])]
        if values.size >= min_windows:
            out[column] = np.quantile(values, 1.0 - significance)
        elif column:
            out[column] = out[column - 1]
    return out
