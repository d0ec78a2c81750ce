"""The feature kinds by name, and the per-frame extractor the rest of PLISS calls.

``KINDS`` is an explicit dict from name to :class:`FeatureKind`; ``FeatureExtractor`` binds a
kind to its codebook, pyramid depth and resizing policy, and turns one image into one histogram.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pliss.errors import PlissInputError
from pliss.features.census import (
    NATURAL_WORDS,
    centrist3_histogram,
    centrist5_descriptors,
    centrist5_histogram,
)
from pliss.features.codebook import Codebook, check_codebook
from pliss.features.dense_sift import DESCRIPTOR_WIDTH, PATCH, dense_sift, sift_histogram
from pliss.features.filterbank import MIN_SIZE, N_FILTERS, texton_descriptors, texton_histogram
from pliss.features.images import check_image, limit_size
from pliss.features.pyramid import check_levels, pyramid_dimension
from pliss.validation import check_choice, check_positive

DEFAULT_MAX_SIDE = 640


@dataclass(frozen=True)
class FeatureKind:
    """What a feature kind needs and provides.

    Attributes
    ----------
    name : str
    summary : str
        One line for help texts.
    min_size : int
        Smallest image side in pixels (one patch).
    descriptor_width : int
        D of the descriptors a codebook clusters; 0 when the kind has natural words.
    natural_words : int
        K of a kind that needs no codebook (CENTRIST 3x3: 256), else 0.
    standardise : bool
        Whether its codebooks standardise descriptor dimensions.
    descriptors : callable or None
        ``image -> (N, D) float32``, the learning set of a codebook.
    histogram : callable
        ``(image, codebook, levels) -> (4^V K,) int64``.
    """

    name: str
    summary: str
    min_size: int
    descriptor_width: int
    natural_words: int
    standardise: bool
    descriptors: Callable[[np.ndarray], np.ndarray] | None
    histogram: Callable[[np.ndarray, Codebook | None, int], np.ndarray]

    @property
    def needs_codebook(self) -> bool:
        """Whether its words are learnt (a k-means codebook) rather than fixed (CENTRIST's
        256 census values)."""
        return self.natural_words == 0


def _centrist3(image, codebook, levels):
    return centrist3_histogram(image, levels=levels)


def _centrist5(image, codebook, levels):
    return centrist5_histogram(image, codebook, levels=levels)


def _sift(image, codebook, levels):
    return sift_histogram(image, codebook, levels=levels)


def _texton(image, codebook, levels):
    return texton_histogram(image, codebook, levels=levels)


KINDS: dict[str, FeatureKind] = {
    "sift": FeatureKind(
        "sift", "dense SIFT, 16x16 patches on an 8-pixel grid, k-means words",
        PATCH, DESCRIPTOR_WIDTH, 0, False, dense_sift, _sift,
    ),
    "centrist3": FeatureKind(
        "centrist3", "3x3 census transform, its 256 codes as words",
        3, 0, NATURAL_WORDS, False, None, _centrist3,
    ),
    "centrist5": FeatureKind(
        "centrist5", "5x5 census transform, 24-bit codes clustered by k-means",
        5, 24, 0, False, centrist5_descriptors, _centrist5,
    ),
    "texton": FeatureKind(
        "texton", "17-D Lab filter bank (Winn-Criminisi-Minka), k-means textons",
        MIN_SIZE, N_FILTERS, 0, True, texton_descriptors, _texton,
    ),
}


def get_kind(name: str) -> FeatureKind:
    """The :class:`FeatureKind` called ``name``; the error lists the valid names."""
    return KINDS[check_choice(name, "kind", KINDS)]


class FeatureExtractor:
    """One image in, one spatial-pyramid histogram out.

    Parameters
    ----------
    kind : {"sift", "centrist3", "centrist5", "texton"}
    codebook : Codebook, optional
        Required by every kind but ``centrist3`` (which refuses one).
    levels : int
        Finest pyramid level V (the paper's two-level pyramid is 1).
    max_side : int or None
        Images whose longer side is larger are shrunk to it first (area averaging, aspect kept,
        never enlarged); ``None`` keeps every image at its size.

    Examples
    --------
    >>> import numpy as np
    >>> extractor = FeatureExtractor("centrist3", levels=1)
    >>> extractor.dimension
    1024
    >>> int(extractor.histogram(np.zeros((240, 320), np.uint8)).sum())
    75684
    """

    def __init__(self, kind: str, *, codebook: Codebook | None = None, levels: int = 1,
                 max_side: int | None = DEFAULT_MAX_SIDE):
        self.spec = get_kind(kind)
        self.kind = self.spec.name
        self.levels = check_levels(levels)
        if max_side is not None:
            max_side = int(check_positive(max_side, "max_side", integer=True))
            if max_side < self.spec.min_size:
                raise PlissInputError(
                    f"max_side (--max-side): expected at least {self.spec.min_size} (one {kind} "
                    "patch), got "
                    f"{max_side}"
                )
        self.max_side = max_side
        if self.spec.needs_codebook:
            if codebook is None:
                raise PlissInputError(
                    f"codebook: kind {kind!r} needs a codebook (a model trained with `pliss train "
                    f"--features {kind}` holds one; `pliss codebook --kind {kind}` learns one)"
                )
            check_codebook(codebook, kind=self.kind, width=self.spec.descriptor_width)
        elif codebook is not None:
            raise PlissInputError(
                f"codebook: kind {kind!r} uses its {self.spec.natural_words} natural words and "
                "takes no codebook", source=codebook.source,
            )
        self.codebook = codebook

    def __repr__(self) -> str:
        return (f"FeatureExtractor({self.kind!r}, levels={self.levels}, n_words={self.n_words}, "
                f"max_side={self.max_side})")

    @property
    def n_words(self) -> int:
        """K, the number of visual words."""
        return self.codebook.n_words if self.codebook is not None else self.spec.natural_words

    @property
    def dimension(self) -> int:
        """``4^V K``, the length of every histogram."""
        return pyramid_dimension(self.levels, self.n_words)

    def prepare(self, image: np.ndarray, *, source: str | None = None) -> np.ndarray:
        """Check ``image`` and apply the resizing policy."""
        image = check_image(image, min_size=self.spec.min_size, source=source)
        resized = limit_size(image, self.max_side)
        if min(resized.shape[:2]) < self.spec.min_size:  # a very elongated image
            raise PlissInputError(
                f"image: {image.shape[1]}x{image.shape[0]} shrunk to max_side={self.max_side} is "
                f"{resized.shape[1]}x{resized.shape[0]}, smaller than one {self.kind} patch "
                f"({self.spec.min_size} px); raise max_side", source=source,
            )
        return resized

    def histogram(self, image: np.ndarray, *, source: str | None = None) -> np.ndarray:
        """Finest-level histogram ``(dimension,)`` int64 of ``image``.

        Parameters
        ----------
        image : (H, W) or (H, W, 3) uint8, uint16 or float in [0, 1]
        source : str, optional
            Where the image came from, named in errors.
        """
        return self.spec.histogram(self.prepare(image, source=source), self.codebook, self.levels)
