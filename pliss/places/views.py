"""How alike the frames of one view are: DCM precisions measured by moments.

A frame is taken as a draw of ``DCM(c theta)`` around a view ``theta``; ``rho = 1 / (1 + c)`` is
the correlation of two of its features. :func:`pooled_correlation` solves ``rho`` from one
moment equation pooled over windows of frames that share a ``theta`` (unbiased however short the
windows, unlike a maximum-likelihood fit); :func:`pliss.places.models.estimate_view_ratio`
compares the ``rho`` of a label's consecutive frames with that of all its frames, and
:func:`view_concentration` carries the ratio over to a place model of any precision.
"""

from __future__ import annotations

import numpy as np


def view_concentration(precision, view_ratio: float):
    """DCM precision of one view of a place of precision ``precision`` (scalar or array): its
    frames are ``view_ratio`` times less correlated, ``1 / (c + 1) = 1 / ((s + 1) ratio)``."""
    return (np.asarray(precision, dtype=float) + 1.0) * float(view_ratio) - 1.0


def pooled_correlation(windows) -> float | None:
    """``rho = 1 / (1 + c)`` of frames drawn from ``DCM(c theta)`` with one ``theta`` per
    window, solved from the moment equation of
    :func:`pliss.places.models.estimate_view_ratio`; clipped to
    ``[1e-10, 1)``, None when no window has frames of more than one count."""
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
