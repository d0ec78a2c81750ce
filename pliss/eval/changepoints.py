"""Change-point metrics: F1 with a margin over several annotators, segment covering, delays.

F1 and covering follow the Turing Change Point Dataset benchmark (van den Burg and Williams,
2020): index 0 counts as a change point in every set; a prediction matches at most one
annotated point within ``margin`` samples (nearest first); precision is taken against the union
of the annotations and recall is averaged over annotators.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from pliss.errors import PlissInputError
from pliss.validation import check_positive


def _as_annotators(annotations) -> list[list[int]]:
    """A flat sequence (empty too) is one annotator's change points; a sequence of them or a
    mapping, several annotators'."""
    if isinstance(annotations, Mapping):
        sets = list(annotations.values())
    else:
        sets = list(annotations)
        if not sets or np.isscalar(sets[0]):
            sets = [sets]
    if not sets:
        raise PlissInputError("annotations: expected at least one annotator's change points")
    return [sorted({int(v) for v in s}) for s in sets]


def true_positives(truth: Iterable[int], predictions: Iterable[int], margin: int = 5) -> set[int]:
    """Annotated points matched one-to-one by a prediction within ``margin`` (nearest first).

    Parameters
    ----------
    truth, predictions : iterable of int
        Annotated and predicted change points (sample indices).
    margin : int
        Samples a prediction may be off by.

    Returns
    -------
    set of int
        The annotated points found, each by its own prediction: a prediction, taken nearest
        first in the order of the annotated points, matches one at most.
    """
    check_positive(margin, "margin", strict=False, integer=True)
    available = set(int(p) for p in predictions)
    matched = set()
    for tau in sorted(set(int(t) for t in truth)):
        close = sorted((abs(tau - x), x) for x in available if abs(tau - x) <= margin)
        if close:
            matched.add(tau)
            available.remove(close[0][1])
    return matched


def f1_score(annotations, predictions: Iterable[int], *, margin: int = 5) -> float:
    """F1 of predicted change points against one or several annotators.

    Parameters
    ----------
    annotations : list of int, list of lists, or {annotator: list}
    predictions : iterable of int
    margin : int
        Samples a prediction may be off by.

    Returns
    -------
    float in [0, 1]
    """
    annotators = [set(a) | {0} for a in _as_annotators(annotations)]
    predicted = {int(p) for p in predictions} | {0}
    union = set().union(*annotators)
    precision = len(true_positives(union, predicted, margin)) / len(predicted)
    recall = float(np.mean([len(true_positives(a, predicted, margin)) / len(a)
                            for a in annotators]))
    if precision + recall == 0:
        return 0.0
    return 2.0 * precision * recall / (precision + recall)


def _segments(changepoints: Iterable[int], n: int) -> np.ndarray:
    bounds = sorted({int(c) for c in changepoints if 0 < int(c) < n})
    edges = np.array([0, *bounds, n])
    return np.column_stack([edges[:-1], edges[1:]])


def covering(annotations, predictions: Iterable[int], n: int) -> float:
    """Segment covering of the predicted partition, averaged over annotators.

    ``C(S, S') = 1/n sum_{A in S} |A| max_{A' in S'} |A & A'| / |A | A'|`` with ``S`` an
    annotated partition and ``S'`` the predicted one, both of ``range(n)``.

    Parameters
    ----------
    annotations : list of int, list of lists, or {annotator: list}
        Change points of one or several annotators (each a segment's first sample).
    predictions : iterable of int
        Predicted change points.
    n : int
        Samples of the series.

    Returns
    -------
    float
        Covering in ``[0, 1]`` (1: the partitions agree), the mean over annotators.
    """
    n = int(check_positive(n, "n", integer=True))
    predicted = _segments(predictions, n)
    scores = []
    for truth in _as_annotators(annotations):
        total = 0.0
        for start, end in _segments(truth, n):
            inter = np.clip(np.minimum(end, predicted[:, 1]) - np.maximum(start, predicted[:, 0]),
                            0, None)
            union = (end - start) + (predicted[:, 1] - predicted[:, 0]) - inter
            total += (end - start) * np.max(inter / union)
        scores.append(total / n)
    return float(np.mean(scores))


@dataclass(frozen=True)
class ChangepointMatch:
    """Predictions counted against true change points within a tolerance.

    ``correct + false_negative`` is the number of true change points; with one-to-one
    matching ``correct + false_positive`` is the number of predictions too.

    Attributes
    ----------
    correct : int
        True change points with a prediction within the tolerance.
    false_positive : int
        Predictions matched to none.
    false_negative : int
        True change points matched by none.
    """

    correct: int
    false_positive: int
    false_negative: int

    @property
    def percent(self) -> float:
        """Correct as a percentage of the true change points (NaN when there is none)."""
        total = self.correct + self.false_negative
        return 100.0 * self.correct / total if total else float("nan")

    def to_dict(self) -> dict:
        """``{"correct", "false_positive", "false_negative", "percent"}`` as ``pliss eval
        --json`` prints them."""
        return {"correct": self.correct, "false_positive": self.false_positive,
                "false_negative": self.false_negative, "percent": self.percent}


def match_changepoints(truth: Iterable[int], predictions: Iterable[int], *,
                       margin: int = 20, one_to_one: bool = True) -> ChangepointMatch:
    """Count correct, false-positive and false-negative change points (index 0 excluded).

    Parameters
    ----------
    truth, predictions : iterable of int
        Frames of the true and the detected change points.
    margin : int
        Frames a detection may be off by.
    one_to_one : bool
        Match each detection to at most one true change point, as many as can be
        (:func:`maximum_matching`; default).
        ``False`` counts as the PLISS paper words it (Sec. VII.A): a true change point is
        found when any detection lies within ``margin`` of it, and a detection is a false
        positive when no true change point does; so one detection between the two changes
        of a short passage (a doorway) finds both.
    """
    check_positive(margin, "margin", strict=False, integer=True)
    truth = {int(t) for t in truth if int(t) != 0}
    predictions = {int(p) for p in predictions if int(p) != 0}
    if not one_to_one:
        found = sum(any(abs(t - p) <= margin for p in predictions) for t in truth)
        stray = sum(not any(abs(t - p) <= margin for t in truth) for p in predictions)
        return ChangepointMatch(found, stray, len(truth) - found)
    correct = maximum_matching(truth, predictions, margin)
    return ChangepointMatch(correct, len(predictions) - correct, len(truth) - correct)


def maximum_matching(truth: Iterable[int], predictions: Iterable[int], margin: int) -> int:
    """The most true change points that detections within ``margin`` find one to one.

    Each true change accepts the detections of an interval ``[t - margin, t + margin]``, all
    as wide, so taking the true changes in order, each the earliest detection still free in
    its interval, is optimal. (TCPD's nearest-first rule, :func:`true_positives`, can be
    beaten: truth 30 and 50, detections 10 and 45, margin 20 match once, not twice.)
    """
    detections = sorted(set(int(p) for p in predictions))
    matched, k = 0, 0
    for tau in sorted(set(int(t) for t in truth)):
        while k < len(detections) and detections[k] < tau - margin:
            k += 1
        if k < len(detections) and detections[k] <= tau + margin:
            matched += 1
            k += 1
    return matched


def detection_delays(truth: Iterable[int], map_run_length: np.ndarray, *,
                     margin: int = 5) -> np.ndarray:
    """Samples after each true change point until the online MAP run length finds it.

    The change at ``tau`` is found at the first ``t >= tau`` whose MAP segment starts within
    ``margin`` of ``tau`` (``|t - map_run_length[t] - tau| <= margin``), before the next change.

    Parameters
    ----------
    truth : iterable of int
        True change points (samples; those outside ``(0, T)`` are left out).
    map_run_length : (T,) int
        The online MAP run length after each sample (``0`` at a change point found at once).
    margin : int
        Samples the MAP segment's start may be off by.

    Returns
    -------
    (K,) float
        Delay per true change point; ``nan`` where it was never found.
    """
    check_positive(margin, "margin", strict=False, integer=True)
    map_run_length = np.asarray(map_run_length)
    n = map_run_length.shape[0]
    starts = np.arange(n) - map_run_length
    truth = sorted(int(t) for t in truth if 0 < int(t) < n)
    delays = []
    for k, tau in enumerate(truth):
        end = truth[k + 1] if k + 1 < len(truth) else n
        hits = np.flatnonzero(np.abs(starts[tau:end] - tau) <= margin)
        delays.append(float(hits[0]) if hits.size else np.nan)
    return np.array(delays)
