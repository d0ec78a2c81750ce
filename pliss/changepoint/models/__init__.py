"""Observation models: one module each, behind the protocol in :mod:`.base`."""

from pliss.changepoint.models.base import ObservationModel
from pliss.changepoint.models.dcm import DCMModel
from pliss.changepoint.models.dirichlet_multinomial import DirichletMultinomialModel
from pliss.changepoint.models.gaussian import GaussianModel

# name -> class, as the command line spells them.
MODELS = {
    "gaussian": GaussianModel,
    "dirichlet-multinomial": DirichletMultinomialModel,
    "dcm": DCMModel,
}

__all__ = ["MODELS", "DCMModel", "DirichletMultinomialModel", "GaussianModel", "ObservationModel"]
