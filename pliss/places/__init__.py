"""Place inference on histogram streams (sections V-VI and Algorithm 1 of the PLISS paper).

- :class:`PlaceModels`, :func:`fit_place_models`, :func:`learn_prior`: trained place models;
  :func:`stream_view_ratio`: an unlabeled stream's view ratio, and :func:`unsupervised_prior`:
  its prior and view ratio, for unsupervised runs.
- :class:`PlaceLabeler`: PLISS online; one :class:`FrameResult` per frame, and
  :func:`distribution_matrix`: a run's results as one ``(T, L)`` array (a map's input).
- :mod:`pliss.places.novelty`: the likelihood-ratio test and its calibration.
- :func:`make_place_stream`: synthetic streams with ground truth.
"""

from pliss.places.labeler import PlaceLabeler
from pliss.places.models import PlaceModels, fit_place_models
from pliss.places.prior import learn_prior, stream_view_ratio, unsupervised_prior
from pliss.places.results import FrameResult, distribution_matrix
from pliss.places.synthetic import PlaceStream, make_place_stream, training_set

__all__ = [
    "FrameResult",
    "PlaceLabeler",
    "PlaceModels",
    "PlaceStream",
    "distribution_matrix",
    "fit_place_models",
    "learn_prior",
    "make_place_stream",
    "stream_view_ratio",
    "training_set",
    "unsupervised_prior",
]
