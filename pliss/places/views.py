"""How alike the frames of one view are: DCM precisions measured by moments.

A frame is taken as a draw of ``DCM(c theta)`` around a view ``theta``; ``rho = 1 / (1 + c)`` is
the correlation of two of its features. :func:`pooled_correlation` solves ``rho`` from one
moment equation pooled over windows of frames that share a ``theta`` (unbiased however short
the windows, unlike a maximum-likelihood fit); :func:`estimate_view_ratio` compares the ``rho``
of a label's consecutive frames with that of all its frames, and :func:`view_concentration`
carries the ratio over to a place model of any precision.
"""

from __future__ import annotations

from itertools import pairwise

import numpy as np

from pliss.errors import PlissInputError
from pliss.places.frames import EXCLUDED_LABELS, check_histograms, run_starts

DEFAULT_VIEW_WINDOW = 8
"""Consecutive training frames of one label that :func:`estimate_view_ratio` compares."""


def view_concentration(precision, view_ratio: float):
    """DCM precision of one view of a place of precision ``precision`` (scalar or array): its
    frames are ``view_ratio`` times less correlated, ``1 / (c + 1) = 1 / ((s + 1) ratio)``."""
    return (np.asarray(precision, dtype=float) + 1.0) * float(view_ratio) - 1.0


def estimate_view_ratio(
    histograms, labels, *, groups=None, window: int = DEFAULT_VIEW_WINDOW
) -> float | None:
    """How much more alike consecutive frames of one label are than its frames at large.

    Frames are taken as draws of ``DCM(c theta)``, and the precision is measured as
    ``rho = 1 / (1 + c)``, the correlation of two features of one frame: once with ``theta``
    the view of a window of ``window`` consecutive frames of one label (runs of one label and
    one ``group``, e.g. the Sequence they come from), once with ``theta`` the label's mean
    over all its frames. Each ``rho`` is solved from one moment equation pooled over its
    windows::

        sum_w Q_w (1 - e_w - f_w rho) = sum_w P_w (a_w + b_w rho)

    ``Q_w`` is the window's spread of counts about its mean proportions ``p`` (each frame's
    squared deviations divided by its total), ``P_w = sum_k p_k (1 - p_k)``, and ``a, b, e, f``
    depend only on the frames' totals; both sides have the same expectation for every view,
    so neither estimate is biased however short the windows (a maximum-likelihood precision
    of 8 frames runs far high, and often diverges). The ratio of the two, one metric for
    both, carries over to the labels' maximum-likelihood models
    (:func:`view_concentration`).

    Parameters
    ----------
    histograms : (T, D) int
        In time order (frames of a Sequence, or every k-th of them).
    labels : (T,) str
        Frames labeled ``transition`` or empty are left out.
    groups : (T,), optional
        Runs never cross a change of group.
    window : int
        Frames per window (at least 2).

    Returns
    -------
    float or None
        ``rho`` of the labels over ``rho`` of the windows; above 1 when a window's frames
        share a view. None when no run holds ``window`` frames (of more than one count).
    """
    histograms = check_histograms(histograms)
    labels = np.asarray(labels).astype(str)
    if labels.shape != (histograms.shape[0],):
        raise PlissInputError(f"labels: expected {histograms.shape[0]} labels (one per "
                              f"histogram), got {labels.shape[0] if labels.ndim else 0}")
    if isinstance(window, bool) or not isinstance(window, (int, np.integer)) or window < 2:
        raise PlissInputError(f"window: expected an integer >= 2, got {window!r}")
    windows, names = [], set()
    for start, end in pairwise(run_starts(labels, groups)):
        if labels[start] not in EXCLUDED_LABELS:
            windows += [histograms[first:first + window]
                        for first in range(start, end - window + 1, window)]
            names.add(labels[start])
    views = pooled_correlation(windows)
    if views is None:
        return None
    # Only labels that gave windows, so that both correlations speak of the same frames.
    places = pooled_correlation([histograms[labels == name] for name in sorted(names)])
    return None if places is None else places / views


def pooled_correlation(windows) -> float | None:
    """``rho = 1 / (1 + c)`` of frames drawn from ``DCM(c theta)`` with one ``theta`` per
    window ``(n_w, D)``, solved from the moment equation of :func:`estimate_view_ratio`;
    clipped to ``[1e-10, 1)``, None when no window has two frames of more than one count."""
    constant = slope = 0.0
    for counts in windows:
        terms = _window_moments(counts)
        constant += terms[0]
        slope += terms[1]
    if slope <= 0.0:
        return None
    return float(np.clip(constant / slope, 1e-10, 1.0 - 1e-10))


def _window_moments(counts: np.ndarray) -> tuple[float, float]:
    """One window's terms of the moment equation: ``(Q (1 - e) - P a, Q f + P b)``."""
    counts = counts.astype(np.float64)
    counts = counts[counts.sum(axis=1) > 0]  # an empty frame says nothing about the view
    if counts.shape[0] < 2:
        return 0.0, 0.0
    totals = counts.sum(axis=1)
    grand = totals.sum()
    mean = counts.sum(axis=0) / grand
    spread = float(((counts - totals[:, None] * mean) ** 2).sum(axis=1) @ (1.0 / totals))
    between = float((mean * (1.0 - mean)).sum())
    # E[spread] = T (a + b rho), E[between] = T (1 - e - f rho), T = sum_k theta_k (1 - theta_k):
    # frame i's deviation from the pooled mean weighs frame j by w_ij = [i == j] - N_i / M.
    share = totals / grand
    a = _weighted(share, totals, totals)
    b = _weighted(share, totals, totals * (totals - 1.0))
    f = float((totals * (totals - 1.0)).sum()) / grand**2
    return spread * (1.0 - 1.0 / grand) - between * a, spread * f + between * b


def _weighted(share: np.ndarray, totals: np.ndarray, g: np.ndarray) -> float:
    """``sum_i sum_j w_ij^2 g_j / N_i`` without the ``(n, n)`` matrix."""
    rows = (1.0 - share) ** 2 * g + share**2 * (g.sum() - g)
    return float((rows / totals).sum())
