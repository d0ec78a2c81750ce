"""The segment the novelty test scores, estimated for the test.

The change-point filter keeps each hypothesis's segment estimate ``alpha_hat`` regularised
by ``prior_strength`` frames of ``alpha0`` (:class:`pliss.changepoint.DCMModel`): heavily
enough that the camera turning to another wall is not a change. The novelty test (eq. 8,
:mod:`pliss.places.novelty`) compares the same estimate with each place's model, and a
short segment's estimate so regularised is mostly ``alpha0``, the stream's average, which
every broad place model explains; so a stronger prior for the change points weakens the
test. :class:`SegmentTest` gives the test an estimator of its own: the MAP segment's last
frames (at most the longest calibrated length) are run through it when a test is due, and
the thresholds are calibrated for it. With the filter's own estimator nothing is
recomputed.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from pliss.changepoint import DCMModel
from pliss.places.models import DEFAULT_PRIOR_STRENGTH
from pliss.places.novelty import DEFAULT_LENGTHS, statistic
from pliss.validation import check_positive

UNSUPERVISED_PRIOR_STRENGTH = 100.0
"""Frames' worth of ``alpha0`` in a segment's estimate when PLISS runs without trained places:
fewer changes where the camera turns, as many found (``benchmarks/RESULTS.md``)."""

UNSUPERVISED_TEST_PRIOR_STRENGTH = 20.0
"""Frames' worth of ``alpha0`` in the estimate the novelty test scores without trained
places, so that the stronger segment prior does not weaken the test."""


def segment_strengths(unsupervised: bool, prior_strength: float | None = None,
                      test_prior_strength: float | None = None) -> tuple[float, float]:
    """The filter's and the novelty test's ``prior_strength``: as given, or by default
    ``DEFAULT_PRIOR_STRENGTH`` (50) and the same with trained places,
    ``UNSUPERVISED_PRIOR_STRENGTH`` (100) and ``UNSUPERVISED_TEST_PRIOR_STRENGTH`` (20)
    without."""
    if prior_strength is None:
        prior_strength = UNSUPERVISED_PRIOR_STRENGTH if unsupervised else DEFAULT_PRIOR_STRENGTH
    prior_strength = float(check_positive(prior_strength, "prior_strength"))
    if test_prior_strength is None:
        test_prior_strength = UNSUPERVISED_TEST_PRIOR_STRENGTH if unsupervised else prior_strength
    return prior_strength, float(check_positive(test_prior_strength, "test_prior_strength"))


class SegmentTest:
    """The novelty statistic of the MAP segment, by the filter's estimator or by its own.

    Parameters
    ----------
    segments : DCMModel
        The change-point filter's segment estimator.
    prior_strength : float, optional
        Frames' worth of ``alpha0`` in the test's estimator; ``None`` (or the filter's value)
        tests the filter's own estimate.
    max_length : int
        The longest segment tested (frames kept for re-estimation).

    Attributes
    ----------
    model : DCMModel
        The estimator the statistic uses, and so the one to calibrate thresholds for.
    """

    def __init__(self, segments: DCMModel, prior_strength: float | None = None, *,
                 max_length: int = max(DEFAULT_LENGTHS)):
        if prior_strength is not None:
            prior_strength = float(check_positive(prior_strength, "test_prior_strength"))
        self.own = prior_strength is None or prior_strength == segments.prior_strength
        self.model = segments if self.own else segments.with_prior_strength(prior_strength)
        self._frames: deque = deque(maxlen=int(max_length))

    def append(self, x: np.ndarray) -> None:
        """The frame ``(D,)`` the filter has just absorbed (thinned as it was)."""
        if not self.own:
            self._frames.append(x)

    def of_segment(self, states: dict, index: int, length: int,
                   alphas: np.ndarray) -> np.ndarray:
        """``(L,)`` statistic of hypothesis ``index``'s segment, its last ``length`` frames,
        against each row of ``alphas``."""
        if self.own:
            return statistic(self.model, states, index, alphas)
        if length > len(self._frames):
            raise ValueError(f"length: at most {len(self._frames)} frames kept, got {length}")
        return self.of_frames(list(self._frames)[-length:], alphas)

    def of_frames(self, frames, alphas: np.ndarray) -> np.ndarray:
        """``(L,)`` statistic of ``frames`` (histograms ``(D,)``) as a segment of their own."""
        if not self.own and self.model.compaction_due():  # its states are all gone by now
            self.model.compact([])
        state = self.model.prior_state()
        for x in frames:
            state = self.model.update(state, x)
        return statistic(self.model, state, 0, alphas)
