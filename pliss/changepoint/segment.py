"""Run a change-point detector over a whole series: the batch face of the online filters."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from pliss.changepoint.exact import ExactBOCPD
from pliss.changepoint.hazard import ConstantHazard, Hazard
from pliss.changepoint.particles import ParticleBOCPD
from pliss.errors import PlissInputError
from pliss.records import same_fields
from pliss.validation import SeedLike, check_array, check_choice

METHODS = {"exact": ExactBOCPD, "particles": ParticleBOCPD}


@dataclass(frozen=True, eq=False, repr=False)
class Segmentation:
    """Change points of a series and the online posterior summaries per sample.

    Attributes
    ----------
    changepoints : (K,) int
        MAP segmentation: 0-based index of the first sample of each segment but the first.
    cp_probability : (T,) float
        ``p(c_t = 0 | y_{0:t})`` per sample (filtering, not smoothing).
    map_run_length : (T,) int
        Most probable run length per sample.
    log_evidence : float
        ``log p(y_{0:T-1})``.
    """

    changepoints: np.ndarray
    cp_probability: np.ndarray
    map_run_length: np.ndarray
    log_evidence: float

    __eq__ = same_fields  # arrays by value (pliss.records)

    def __repr__(self) -> str:
        return (f"Segmentation(n={self.n}, changepoints={self.changepoints.tolist()}, "
                f"log_evidence={self.log_evidence:.6g})")

    @property
    def n(self) -> int:
        """Samples segmented."""
        return int(self.cp_probability.shape[0])

    def to_dict(self) -> dict:
        """JSON-ready ``{"n", "changepoints", "cp_probability", "map_run_length"}``."""
        return {
            "n": self.n,
            "changepoints": self.changepoints.tolist(),
            "cp_probability": self.cp_probability.tolist(),
            "map_run_length": self.map_run_length.tolist(),
        }


def segment(
    data: Any,
    model: Any,
    *,
    hazard: Hazard | None = None,
    method: str = "exact",
    n_particles: int = 100,
    prune_threshold: float | None = None,
    max_run_length: int | None = None,
    rng: SeedLike = None,
) -> Segmentation:
    """Detect change points in ``data`` online, one sample at a time.

    Parameters
    ----------
    data : (T,) or (T, D) array
        The series; each row is one sample for ``model``.
    model : ObservationModel
        E.g. :class:`~pliss.changepoint.GaussianModel` (``dim`` must match ``D``). A
        :class:`~pliss.changepoint.DCMModel`'s registry of large counts is compacted to the
        filter's states on the way, so states of it made elsewhere are not to be used after.
    hazard : Hazard, optional
        Defaults to :class:`ConstantHazard` with ``lambda = 250``.
    method : {"exact", "particles"}
    n_particles : int
        With ``method="particles"``.
    prune_threshold : float, optional
        With ``method="exact"`` only (refused with particles).
    max_run_length : int, optional
        With ``method="exact"`` only: keep at most this many run lengths (the longest take
        the mass of those dropped, :class:`ExactBOCPD`). Without it or pruning, the exact
        filter's step costs O(t): fine for a few thousand samples, slow for long series.
    rng : int or numpy.random.Generator, optional
        With ``method="particles"`` only (refused with the exact filter).

    Returns
    -------
    Segmentation
    """
    check_choice(method, "method", METHODS)
    data = check_array(data, "data", ndim=(1, 2), dtype=None, min_rows=1)
    if data.ndim == 1:
        data = data[:, None]
    hazard = ConstantHazard(250.0) if hazard is None else hazard
    if not callable(getattr(hazard, "log_hazard", None)):  # any object with log_hazard serves
        raise PlissInputError(f"hazard: expected a Hazard (e.g. ConstantHazard(250), an "
                              f"expected segment length of 250 samples), got {hazard!r}")
    if method == "exact":
        if rng is not None:
            raise PlissInputError("rng: only with method='particles' (the exact filter draws "
                                  "nothing)")
        detector = ExactBOCPD(model, hazard, prune_threshold=prune_threshold,
                              max_run_length=max_run_length)
    else:
        for name, value in (("prune_threshold", prune_threshold),
                            ("max_run_length", max_run_length)):
            if value is not None:
                raise PlissInputError(f"{name}: only with method='exact' (the particle "
                                      "filter keeps n_particles)")
        detector = ParticleBOCPD(model, hazard, n_particles=n_particles, rng=rng)
    steps = []
    compaction_due = getattr(model, "compaction_due", lambda: False)
    for t, row in enumerate(data):
        if compaction_due():  # a DCM's registry, on long series
            detector.compact(model)
        try:
            steps.append(detector.update(row))
        except PlissInputError as exc:  # the model names the sample; say which row it is
            raise PlissInputError(f"data row {t}: {exc}") from None
    return Segmentation(
        changepoints=detector.changepoints(),
        cp_probability=np.array([s.cp_probability for s in steps]),
        map_run_length=np.array([s.map_run_length for s in steps], dtype=np.int64),
        log_evidence=float(sum(s.log_evidence for s in steps)),
    )
