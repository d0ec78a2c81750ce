"""PLISS: place labeling through image sequence segmentation.

Subpackages
-----------
changepoint
    Online Bayesian change-point detection (exact and particle run-length posteriors)
    over any vector stream, through small observation models.
places
    Place inference on histogram streams: label posterior per segment, the novelty test,
    online place models.
features
    Images to spatial-pyramid histograms of visual words (dense SIFT, CENTRIST, textons).
maps
    Label a grid map from what the camera viewed, cleaned by a CRF (alpha-expansion).
io
    The on-disk Sequence format and readers of real recordings.
eval
    Metrics against ground truth.
"""

from pliss.errors import PlissError, PlissInputError

__version__ = "0.1.0"

__all__ = ["PlissError", "PlissInputError", "__version__"]
