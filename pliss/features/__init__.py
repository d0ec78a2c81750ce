"""Image features: every image becomes a spatial-pyramid histogram of visual words.

Kinds (``KINDS``): dense SIFT (``sift``), CENTRIST 3x3 and 5x5 (``centrist3``, ``centrist5``) and
17-D Lab textons (``texton``). One public function per kind turns an image into its finest-level
histogram ``(4^V K,)`` int64; :class:`FeatureExtractor` binds a kind to a codebook and pyramid
depth for per-frame use; :func:`extract_histograms` runs it over a Sequence or image folder.
"""

from pliss.features.census import census_transform, centrist3_histogram, centrist5_histogram
from pliss.features.codebook import Codebook, learn_codebook, load_codebook, save_codebook
from pliss.features.dense_sift import dense_sift, sift_histogram
from pliss.features.extract import (
    HistogramTable,
    ImageSource,
    extract_histograms,
    learn_codebook_from_images,
    save_histograms,
)
from pliss.features.filterbank import filter_bank, texton_histogram
from pliss.features.pyramid import pyramid_dimension, pyramid_levels
from pliss.features.registry import KINDS, FeatureExtractor, FeatureKind

__all__ = [
    "KINDS",
    "Codebook",
    "FeatureExtractor",
    "FeatureKind",
    "HistogramTable",
    "ImageSource",
    "census_transform",
    "centrist3_histogram",
    "centrist5_histogram",
    "dense_sift",
    "extract_histograms",
    "filter_bank",
    "learn_codebook",
    "learn_codebook_from_images",
    "load_codebook",
    "pyramid_dimension",
    "pyramid_levels",
    "save_codebook",
    "save_histograms",
    "sift_histogram",
    "texton_histogram",
]
