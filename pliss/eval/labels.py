"""Frame-labeling metrics: plain accuracy, per category, after Hungarian matching, and how
discovered labels group the frames (purity and inverse purity)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from pliss.errors import PlissInputError


def _pair(truth, predicted) -> tuple[np.ndarray, np.ndarray]:
    truth = np.asarray(truth).astype(str)
    predicted = np.asarray(predicted).astype(str)
    if truth.shape != predicted.shape or truth.ndim != 1:
        raise PlissInputError(
            f"labels: expected two (T,) label arrays of equal length, got {truth.shape} and "
            f"{predicted.shape}")
    return truth, predicted


def frame_accuracy(truth, predicted) -> float:
    """Share of frames whose predicted label equals the true one: ``(T,)`` labels each,
    a float in [0, 1] (NaN without frames)."""
    truth, predicted = _pair(truth, predicted)
    return float(np.mean(truth == predicted)) if truth.size else float("nan")


def per_category_accuracy(truth, predicted) -> dict[str, float]:
    """Accuracy over the frames of each true category (recall per class)."""
    truth, predicted = _pair(truth, predicted)
    return {name: float(np.mean(predicted[truth == name] == name)) for name in np.unique(truth)}


@dataclass(frozen=True)
class Matching:
    """A one-to-one assignment of predicted labels to true labels.

    Attributes
    ----------
    accuracy : float
        Share of frames whose predicted label maps onto their true label.
    mapping : dict
        Predicted label -> true label (unmatched predicted labels are absent).
    """

    accuracy: float
    mapping: dict

    def relabel(self, predicted) -> np.ndarray:
        """Predicted labels translated through the mapping (unmatched ones kept)."""
        return np.array([self.mapping.get(p, p) for p in np.asarray(predicted).astype(str)])


def hungarian_matching(truth, predicted, *, keep: tuple[str, ...] = ()) -> Matching:
    """Match predicted labels to true ones so the most frames agree (Hungarian algorithm).

    Used when labels are discovered (``new-1``, ``new-2``...) rather than named: each
    predicted label may stand for at most one true label and vice versa.

    Parameters
    ----------
    truth, predicted : (T,) str
    keep : tuple of str
        Predicted labels that keep their own name (known, trained labels).
    """
    truth, predicted = _pair(truth, predicted)
    true_names = list(np.unique(truth))
    free = [p for p in np.unique(predicted) if p not in keep]
    mapping = {p: p for p in keep}
    if free:
        t_index = {n: k for k, n in enumerate(true_names)}
        p_index = {n: k for k, n in enumerate(free)}
        counts = np.zeros((len(free), len(true_names)))
        taken = set(keep)
        for t, p in zip(truth, predicted, strict=True):
            if p in p_index and t not in taken:
                counts[p_index[p], t_index[t]] += 1
        rows, cols = linear_sum_assignment(-counts)
        for r, c in zip(rows, cols, strict=True):
            if counts[r, c] > 0:
                mapping[str(free[r])] = str(true_names[c])
    mapped = np.array([mapping.get(p, "\0unmatched") for p in predicted])
    return Matching(float(np.mean(mapped == truth)) if truth.size else float("nan"), mapping)


@dataclass(frozen=True)
class Clustering:
    """How discovered labels group the frames, beside the one-to-one matching's accuracy.

    A matching scores only one label per true label; these say whether the run found too few
    labels (one taking several rooms) or too many (a room split among several).

    Attributes
    ----------
    n_labels, n_truths : int
        Numbers of distinct predicted and true labels.
    purity : float
        Share of frames whose predicted label's most common true label is theirs: low when a
        label takes several rooms.
    inverse_purity : float
        Share of frames whose true label's most common predicted label is theirs: low when a
        room is split among labels.
    largest_share : float
        Share of frames given the most common predicted label.
    """

    n_labels: int
    n_truths: int
    purity: float
    inverse_purity: float
    largest_share: float


def clustering(truth, predicted) -> Clustering:
    """How ``predicted`` labels group the frames of each ``truth`` label.

    Parameters
    ----------
    truth, predicted : (T,) str
        One label a frame, ``T >= 1``.

    Returns
    -------
    Clustering
        Numbers of labels, purity, inverse purity and the largest label's share.

    Raises
    ------
    PlissInputError
        Arrays of different lengths, or no frame.
    """
    truth, predicted = _pair(truth, predicted)
    if not truth.size:
        raise PlissInputError("labels: expected at least one frame to score, got none")
    true_names, true_index = np.unique(truth, return_inverse=True)
    names, index = np.unique(predicted, return_inverse=True)
    counts = np.zeros((len(names), len(true_names)), dtype=np.int64)
    np.add.at(counts, (index, true_index), 1)
    n = truth.size
    return Clustering(n_labels=len(names), n_truths=len(true_names),
                      purity=float(counts.max(axis=1).sum() / n),
                      inverse_purity=float(counts.max(axis=0).sum() / n),
                      largest_share=float(counts.sum(axis=1).max() / n))
