"""Resampling as pure functions from weights to the indexes (and weights) that survive."""

from __future__ import annotations

import numpy as np


def fearnhead_clifford(
    weights: np.ndarray, n_keep: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Optimal resampling of Fearnhead and Clifford (2003), without duplicates.

    Keeps at most ``n_keep`` of the ``n`` particles. A threshold ``a`` solves
    ``sum_i min(w_i / a, 1) = n_keep``; particles with ``w_i >= a`` survive with their weight,
    the others are resampled by stratified sampling with spacing ``a`` (each at most once, with
    probability ``w_i / a``) and survivors get weight ``a``. The result is unbiased and
    minimises the expected squared error among such schemes.

    Parameters
    ----------
    weights : (n,) float
        Non-negative weights summing to 1.
    n_keep : int
        Number of particles to keep, ``n_keep < n``.
    rng : numpy.random.Generator

    Returns
    -------
    indices : (n_keep,) int
        Survivors, in increasing order.
    new_weights : (n_keep,) float
        Their weights, summing to 1.
    """
    n = weights.shape[0]
    if n <= n_keep:
        return np.arange(n), weights / weights.sum()
    order = np.argsort(-weights, kind="stable")
    sorted_w = weights[order]
    # remaining[k] = sum of the weights from rank k on.
    remaining = np.cumsum(sorted_w[::-1])[::-1]
    ks = np.arange(n_keep)
    # Keeping the k heaviest as they are is consistent when the (k+1)-th falls below the
    # threshold remaining[k] / (n_keep - k) that the rest would get.
    valid = sorted_w[ks] * (n_keep - ks) < remaining[ks]
    k = int(np.argmax(valid)) if valid.any() else n_keep
    kept = np.sort(order[:k])
    if k == n_keep:
        return kept, weights[kept] / weights[kept].sum()
    threshold = remaining[k] / (n_keep - k)
    candidates = np.sort(order[k:])
    cumulative = np.cumsum(weights[candidates])
    positions = rng.uniform(0.0, threshold) + threshold * np.arange(n_keep - k)
    picks = np.searchsorted(cumulative, positions, side="right")
    picks = np.minimum(picks, candidates.shape[0] - 1)
    selected = candidates[np.unique(picks)]
    indices = np.concatenate([kept, selected])
    new_weights = np.concatenate([weights[kept], np.full(selected.shape[0], threshold)])
    order_out = np.argsort(indices)
    indices, new_weights = indices[order_out], new_weights[order_out]
    return indices, new_weights / new_weights.sum()
