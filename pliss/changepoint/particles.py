"""Rao-Blackwellized particle change-point detection (PLISS section IV.D).

At most ``N`` run-length hypotheses (particles) survive each step. The segment parameters are
integrated out (for :class:`~pliss.changepoint.DCMModel`, a frame's multinomial is; the
segment's ``alpha`` is a point estimate, as in the paper), so a particle is just a run length
with its segment statistic, and particles never duplicate: Fearnhead and Clifford's optimal
resampling (:func:`pliss.changepoint.resampling.fearnhead_clifford`) keeps the heavy ones as
they are and resamples the light ones without replacement. Time and memory per step are
O(N), whatever the length of the stream.
"""

from __future__ import annotations

import numpy as np

from pliss.changepoint.filter import RunLengthFilter
from pliss.changepoint.hazard import Hazard
from pliss.changepoint.models.base import ObservationModel
from pliss.changepoint.resampling import fearnhead_clifford
from pliss.validation import SeedLike, as_generator, check_positive


class ParticleBOCPD(RunLengthFilter):
    """Change-point detection with at most ``n_particles`` run-length hypotheses.

    Parameters
    ----------
    model : ObservationModel
    hazard : Hazard
    n_particles : int
        ``N``, the most hypotheses kept (the paper uses 100).
    rng : int or numpy.random.Generator, optional
        Seed of the resampling; one seed reproduces a run.
    record_threshold : float, optional
        See :class:`RunLengthFilter`.
    map_segmentation : bool
        See :class:`RunLengthFilter`.
    """

    def __init__(
        self,
        model: ObservationModel,
        hazard: Hazard,
        *,
        n_particles: int = 100,
        rng: SeedLike = None,
        record_threshold: float | None = None,
        map_segmentation: bool = True,
    ):
        super().__init__(
            model, hazard, record_threshold=record_threshold, map_segmentation=map_segmentation
        )
        self.n_particles = int(check_positive(n_particles, "n_particles", integer=True))
        self.rng = as_generator(rng)

    def _repr_settings(self) -> dict:
        return {"n_particles": self.n_particles}

    def _reduce(self, log_probs: np.ndarray, run_lengths: np.ndarray):
        if log_probs.shape[0] <= self.n_particles:
            return None
        weights = np.exp(log_probs - log_probs.max())
        self._mark_rng(self.rng)
        indices, new_weights = fearnhead_clifford(
            weights / weights.sum(), self.n_particles, self.rng
        )
        with np.errstate(divide="ignore"):
            return indices, np.log(new_weights)
