"""Place inference on histogram streams (sections V-VI and Algorithm 1 of the PLISS paper).

- :class:`PlaceModels`, :func:`fit_place_models`, :func:`learn_prior`: trained place models;
  :func:`stream_view_ratio`: an unlabeled stream's view ratio, and :func:`unsupervised_prior`:
  its prior and view ratio, for unsupervised runs.
- :class:`PlaceLabeler`: PLISS online; one :class:`FrameResult` per frame, and
  :func:`distribution_matrix`: a run's results as one ``(T, L)`` array (a map's input).
- :mod:`pliss.places.novelty`: the likelihood-ratio test and :func:`calibrate_places`, the
  thresholds trained models store.
- :func:`make_place_stream`: synthetic streams with ground truth.
"""

from pliss.places.fitting import fit_place_models
from pliss.places.labeler import PlaceLabeler
from pliss.places.models import PlaceModels
from pliss.places.novelty import calibrate_places
from pliss.places.prior import learn_prior, stream_view_ratio, unsupervised_prior
from pliss.places.results import FrameResult, distribution_matrix
from pliss.places.synthetic import PlaceStream, make_place_stream, training_set

__all__ = [
    "FrameResult",
    "PlaceLabeler",
    "PlaceModels",
    "PlaceStream",
    "calibrate_places",
    "distribution_matrix",
    "fit_place_models",
    "learn_prior",
    "make_place_stream",
    "stream_view_ratio",
    "training_set",
    "unsupervised_prior",
]
