"""Online Bayesian change-point detection over any vector stream.

The engine knows nothing of images: it consumes samples through an observation model
(:mod:`pliss.changepoint.models`) and a hazard (:mod:`pliss.changepoint.hazard`).

- :class:`ExactBOCPD`: the exact run-length posterior (optionally pruned).
- :class:`ParticleBOCPD`: at most N hypotheses, Fearnhead-Clifford resampling.
- :func:`segment`: either over a whole series, returning a :class:`Segmentation`.
"""

from pliss.changepoint.exact import ExactBOCPD
from pliss.changepoint.filter import RunLengthFilter, StepResult
from pliss.changepoint.hazard import ConstantHazard, Hazard
from pliss.changepoint.models import (
    MODELS,
    DCMModel,
    DirichletMultinomialModel,
    GaussianModel,
    ObservationModel,
)
from pliss.changepoint.particles import ParticleBOCPD
from pliss.changepoint.segment import METHODS, Segmentation, segment

__all__ = [
    "METHODS",
    "MODELS",
    "ConstantHazard",
    "DCMModel",
    "DirichletMultinomialModel",
    "ExactBOCPD",
    "GaussianModel",
    "Hazard",
    "ObservationModel",
    "ParticleBOCPD",
    "RunLengthFilter",
    "Segmentation",
    "StepResult",
    "segment",
]
