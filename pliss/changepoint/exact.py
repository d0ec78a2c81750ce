"""Exact Bayesian online change-point detection (Adams and MacKay; PLISS section IV.A-C)."""

from __future__ import annotations

import numpy as np

from pliss.changepoint.filter import RunLengthFilter
from pliss.changepoint.hazard import Hazard
from pliss.changepoint.models.base import ObservationModel
from pliss.validation import check_positive, check_probability


class ExactBOCPD(RunLengthFilter):
    """The exact run-length posterior: O(t) time and memory at step ``t``.

    Parameters
    ----------
    model : ObservationModel
    hazard : Hazard
    prune_threshold : float, optional
        Drop hypotheses whose posterior probability falls below this (the MAP one is always
        kept). ``None`` (default) keeps every hypothesis: the posterior is exact.
    max_run_length : int, optional
        Keep the run lengths below this (truncation, as some peers do): the posterior mass of
        longer runs moves to the longest run kept, whose statistics are those of its last
        ``max_run_length - 1`` samples, so a segment longer than the cap is not taken for a
        change (dropping that mass would). With pruning, the runs that began at a multiple
        of ``max_run_length // 2`` samples are kept whatever their probability (three at
        most), so the run taking that mass holds at least that many. The MAP
        segmentation cuts such a segment into pieces of at most ``max_run_length``
        samples.
    record_threshold : float, optional
        See :class:`RunLengthFilter`.
    map_segmentation : bool
        See :class:`RunLengthFilter`.

    Examples
    --------
    >>> import numpy as np
    >>> from pliss.changepoint import ConstantHazard, GaussianModel
    >>> data = np.r_[np.zeros(30), np.full(30, 5.0)] + np.random.default_rng(0).normal(size=60)
    >>> bocpd = ExactBOCPD(GaussianModel(), ConstantHazard(100))
    >>> for x in data:
    ...     _ = bocpd.update(x)
    >>> bocpd.changepoints().tolist()
    [30]
    """

    def __init__(
        self,
        model: ObservationModel,
        hazard: Hazard,
        *,
        prune_threshold: float | None = None,
        max_run_length: int | None = None,
        record_threshold: float | None = None,
        map_segmentation: bool = True,
    ):
        super().__init__(
            model, hazard, record_threshold=record_threshold, map_segmentation=map_segmentation
        )
        self.prune_threshold = (
            None
            if prune_threshold is None
            else check_probability(prune_threshold, "prune_threshold")
        )
        self.max_run_length = (
            None
            if max_run_length is None
            else int(check_positive(max_run_length, "max_run_length", integer=True))
        )

    def _repr_settings(self) -> dict:
        return {"max_run_length": self.max_run_length, "prune_threshold": self.prune_threshold}

    def _reduce(self, log_probs: np.ndarray, run_lengths: np.ndarray):
        log_probs = log_probs.copy()
        keep = np.ones(log_probs.shape[0], dtype=bool)
        longer = np.zeros_like(keep)
        if self.max_run_length is not None:
            longer = run_lengths >= self.max_run_length  # by value: pruning leaves gaps
            keep &= ~longer
        if self.prune_threshold is not None:
            best = int(np.argmax(np.where(keep, log_probs, -np.inf)))
            kept = log_probs >= np.log(self.prune_threshold)
            if self.max_run_length is not None:
                # Runs that began at a multiple of half the cap survive pruning, so one of
                # at least half the cap is there to take the longer runs' mass.
                every = max(1, self.max_run_length // 2)
                kept |= (self.t - run_lengths) % every == 0
            keep &= kept
            keep[best] = True
        if longer.any():
            last = int(np.flatnonzero(keep)[-1])  # the longest run kept; run lengths ascend
            log_probs[last] = np.logaddexp.reduce(np.r_[log_probs[last], log_probs[longer]])
        if keep.all():
            return None
        indices = np.flatnonzero(keep)
        kept = log_probs[indices]
        return indices, kept - np.logaddexp.reduce(kept)
