"""Online learning of the places a run discovers.

A place found in a run is first the regularised DCM fit to its own segment. PLISS "can learn
and update place models online, which is helpful in cases where measurements from the same
category show variation" (Sec. I of the paper): each later segment labeled as the place adds
its statistics to the place's and the model is fitted again to all of them, so a room first
seen from one wall comes to know its other walls when the robot returns. The place's novelty
thresholds are bootstrapped again for the frames and visits it has learnt from (its
:class:`PlaceNull`), once the frames have grown by ``RECALIBRATION_GROWTH``.

The filter notices a segment's end a few frames late, so the segment a place learns from is
read from a :class:`SegmentTrail`: the MAP segment's statistics at each of its last frames.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, replace

import numpy as np

from pliss.changepoint import DCMModel
from pliss.changepoint.polya import PolyaStatistics, fit_alpha
from pliss.places.novelty import Calibration
from pliss.places.prior import ALPHA_FLOOR

TRAIL_LENGTH = 32
"""Frames of statistics a trail keeps: the filter confirms a change within a few frames."""

FOUND_PLACE_PRIOR_FRAMES = 10.0
"""Frames' worth of ``alpha0`` regularising the models of the places an unsupervised run finds
(and their null's re-fits): 8-15 label the rendered homes' rooms 3-4 points better than 1,
the supervised default (``benchmarks/RESULTS.md``)."""

RECALIBRATION_GROWTH = 1.5
"""A discovered place learning from its revisits is calibrated again once its frames have
grown by this factor since its last calibration: the thresholds follow the frames' number
slowly, and every calibration stalls the run (``benchmarks/RESULTS.md``)."""


@dataclass
class PlaceNull:
    """A label's novelty thresholds and the training its null's re-fitted models repeat.

    Attributes
    ----------
    calibration : Calibration or None
        None until calibrated.
    training_frames, training_visits : int or None
        Frames and visits the place was fitted to (None: unknown).
    prior_strength : float or None
        The Gamma prior's rate of a discovered place's regularised fit towards ``alpha0``,
        which the re-fits repeat (None: maximum likelihood).
    statistics : PolyaStatistics or None
        The frames a discovered place has learnt from (None: a trained place).
    calibrated_frames : int or None
        ``training_frames`` when ``calibration`` was made.
    """

    calibration: Calibration | None = None
    training_frames: int | None = None
    training_visits: int | None = None
    prior_strength: float | None = None
    statistics: PolyaStatistics | None = None
    calibrated_frames: int | None = None

    def learnt(self, stats: PolyaStatistics, prior_strength: float | None) -> PlaceNull:
        """The null of the place fitted to ``stats``, one visit more: its calibration is
        kept until the frames grow by ``RECALIBRATION_GROWTH``."""
        frames = stats.n_docs - stats.totals.get(0, 0)  # an empty frame teaches nothing
        keep = (self.calibration is not None
                and frames < RECALIBRATION_GROWTH * self.calibrated_frames)
        return replace(self, calibration=self.calibration if keep else None,
                       training_frames=frames, training_visits=self.training_visits + 1,
                       prior_strength=prior_strength, statistics=stats,
                       calibrated_frames=self.calibrated_frames if keep else None)


class SegmentTrail:
    """The MAP segment's statistics over its last frames, each with the label the run output
    one frame before (whatever the caller records: an index or a name).

    Attributes
    ----------
    start : int or None
        First frame of the segment followed (None before the first).
    """

    def __init__(self, length: int = TRAIL_LENGTH):
        self.start: int | None = None
        self._entries: deque = deque(maxlen=length)

    def restart(self, start: int, frame: int, row: dict, label) -> None:
        """Follow a new segment from ``start``, its statistics ``row`` at ``frame``."""
        self.start = start
        self._entries.clear()
        self.append(frame, row, label)

    def append(self, frame: int, row: dict, label) -> None:
        """The segment's statistics ``row`` at ``frame`` and the label output at ``frame - 1``."""
        self._entries.append((frame, row, label))

    def rows(self) -> list[dict]:
        """The statistics the trail holds, oldest first."""
        return [entry[1] for entry in self._entries]

    def replace_rows(self, rows: list[dict]) -> None:
        """Put ``rows`` (as :meth:`rows` gave them, renumbered) in place of the trail's."""
        self._entries = deque(((frame, row, label) for (frame, _, label), row in
                               zip(self._entries, rows, strict=True)),
                              maxlen=self._entries.maxlen)

    def at_end(self, end: int) -> tuple[dict, object]:
        """The segment's statistics at frame ``end`` (its last) and the label output at it.

        Frames older than the trail give its oldest entry.
        """
        kept = [entry for entry in self._entries if entry[0] <= end]
        row = (kept[-1] if kept else self._entries[0])[1]
        later = [entry for entry in self._entries if entry[0] <= end + 1]
        label = (later[-1] if later else self._entries[0])[2]
        return row, label


def fit_place(segments: DCMModel, stats: PolyaStatistics, alpha_init: np.ndarray,
              prior_frames: float) -> tuple[np.ndarray, float]:
    """A discovered place's model: the segment model's regularised estimate on ``stats``,
    run to convergence (maximum likelihood is degenerate on a short segment).

    Parameters
    ----------
    segments : DCMModel
        The run's segment model; its ``alpha0`` is the prior.
    stats : PolyaStatistics
        The frames the place has been seen in.
    alpha_init : (D,) float
        Starting point (the place's current model).
    prior_frames : float
        Frames' worth of ``alpha0`` in the fit.

    Returns
    -------
    alpha : (D,) float
    prior_strength : float
        The Gamma prior's rate used (``tau`` of :func:`pliss.changepoint.polya.fit_alpha`).
    """
    strength = prior_frames * segments.prior_rate_per_frame(stats)
    fit = fit_alpha(stats, method="newton", alpha_init=alpha_init, prior_alpha=segments.alpha0,
                    prior_strength=strength, tol=1e-6, max_iter=200, floor=ALPHA_FLOOR)
    return fit.alpha, strength


def compact_segments(segments: DCMModel, filter_, trails: list[SegmentTrail]) -> None:
    """Forget the segment model's registered large counts that neither a hypothesis of
    ``filter_`` nor a row of ``trails`` still holds (:meth:`DCMModel.compact`): over a long
    stream the registry would otherwise grow without end and slow every step."""
    rows = iter(filter_.compact(segments, [row for trail in trails for row in trail.rows()]))
    for trail in trails:
        trail.replace_rows([next(rows) for _ in trail.rows()])
