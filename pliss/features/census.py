"""CENTRIST: histograms of census-transform codes (Wu and Rehg 2011, census of Zabih and Woodfill).

The census transform of a pixel compares its grey value with each neighbour in a p x p patch
centred on it: bit 1 where the centre is greater than or equal to the neighbour. Bits are taken
in row-major order over the patch (top-left neighbour first) and the first is the most
significant, so the 3x3 code is ``sum_k b_k 2^(7-k)``.

- 3x3 patches give 8 bits: the 256 codes are the words themselves (no codebook).
- 5x5 patches give 24 bits; the codes are clustered into K words (256 in the paper) by k-means on
  their 0/1 bit vectors, so Euclidean distance between codes is the square root of their
  Hamming distance.

Borders: only pixels whose whole patch lies inside the image get a code, so an H x W image gives
``(H - p + 1) x (W - p + 1)`` codes, the code ``[i, j]`` belonging to pixel ``(i + r, j + r)``
with ``r = p // 2``. Grey values are 8-bit whatever the image's type (ITU-R 601 luma of the
image rounded to 0-255, as CENTRIST's grey images are) and compared exactly, so a frame as
uint8, uint16 or float in [0, 1] gives one histogram: ties (flat walls) would otherwise be
broken by rounding noise.

As PLISS describes it (and unlike Wu and Rehg's CENTRIST), every code is kept (the codes 0 and
255 are not removed, no PCA): the model needs the counts of all codes. A flat patch, all ties,
is code 255, so bare-wall frames are mostly that code.
"""

from __future__ import annotations

import numpy as np

from pliss.errors import PlissInputError
from pliss.features.codebook import Codebook, check_codebook
from pliss.features.images import check_image, to_grey_u8
from pliss.features.pyramid import check_levels, grid_histogram

CENSUS_PATCHES = (3, 5)
NATURAL_WORDS = 256  # 3x3 codes


def _neighbours(patch: int) -> list[tuple[int, int]]:
    centre = patch // 2
    return [(dy, dx) for dy in range(patch) for dx in range(patch) if (dy, dx) != (centre, centre)]


def census_transform(grey: np.ndarray, *, patch: int = 3) -> np.ndarray:
    """Census codes of every pixel whose ``patch`` x ``patch`` neighbourhood is inside the image.

    Parameters
    ----------
    grey : (H, W) array
        Grey image, any real dtype (compared as given).
    patch : {3, 5}
        Patch side in pixels.

    Returns
    -------
    (H - patch + 1, W - patch + 1) uint8 for 3x3, uint32 for 5x5
        Codes, most significant bit = top-left neighbour.

    Examples
    --------
    >>> import numpy as np
    >>> census_transform(np.array([[1, 2, 3], [4, 5, 6], [7, 8, 9]], np.uint8))
    array([[240]], dtype=uint8)
    """
    if patch not in CENSUS_PATCHES:
        raise PlissInputError(f"patch: expected one of {CENSUS_PATCHES}, got {patch!r}")
    grey = np.asarray(grey)
    if grey.ndim != 2 or min(grey.shape) < patch:
        raise PlissInputError(
            f"grey: expected a 2-D image of at least {patch}x{patch} pixels, got shape {grey.shape}"
        )
    height, width = grey.shape[0] - patch + 1, grey.shape[1] - patch + 1
    r = patch // 2
    centre = grey[r : r + height, r : r + width]
    codes = np.zeros((height, width), np.uint8 if patch == 3 else np.uint32)
    bit = np.empty((height, width), bool)
    for dy, dx in _neighbours(patch):  # in place: shift the code left, or in the next bit
        np.greater_equal(centre, grey[dy : dy + height, dx : dx + width], out=bit)
        np.left_shift(codes, 1, out=codes)
        np.bitwise_or(codes, bit.view(np.uint8), out=codes)
    return codes


def census_bits(codes: np.ndarray, *, patch: int = 5) -> np.ndarray:
    """Unpack census codes into ``(N, n_bits)`` float32 0/1 vectors, most significant bit first."""
    n_bits = patch * patch - 1
    flat = np.asarray(codes, dtype=np.uint32).ravel()
    shifts = np.arange(n_bits - 1, -1, -1, dtype=np.uint32)
    return ((flat[:, None] >> shifts) & np.uint32(1)).astype(np.float32)


def centrist3_histogram(image: np.ndarray, *, levels: int = 1) -> np.ndarray:
    """CENTRIST 3x3 spatial-pyramid histogram (256 natural words).

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8, uint16 or float in [0, 1]
        At least 3x3 pixels.
    levels : int
        Finest pyramid level V.

    Returns
    -------
    (4^V * 256,) int64
        Finest-level cells in row-major order, 256 bins each; sums to (H - 2)(W - 2).
    """
    levels = check_levels(levels)
    image = check_image(image, min_size=3)
    codes = census_transform(to_grey_u8(image), patch=3)
    return grid_histogram(codes, offset=1, shape=image.shape[:2], levels=levels,
                          n_words=NATURAL_WORDS)


def centrist5_descriptors(image: np.ndarray) -> np.ndarray:
    """5x5 census codes of ``image`` as ``(N, 24)`` float32 bit vectors (for codebook learning)."""
    image = check_image(image, min_size=5)
    return census_bits(census_transform(to_grey_u8(image), patch=5), patch=5)


def centrist5_histogram(image: np.ndarray, codebook: Codebook, *, levels: int = 1) -> np.ndarray:
    """CENTRIST 5x5 spatial-pyramid histogram: 24-bit codes quantised by ``codebook``.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8, uint16 or float in [0, 1]
        At least 5x5 pixels.
    codebook : Codebook
        K words over 24-D bit vectors.
    levels : int
        Finest pyramid level V.

    Returns
    -------
    (4^V K,) int64
        Sums to (H - 4)(W - 4).
    """
    levels = check_levels(levels)
    codebook = check_codebook(codebook, kind="centrist5", width=24)
    image = check_image(image, min_size=5)
    codes = census_transform(to_grey_u8(image), patch=5)
    # Images repeat codes heavily (flat walls give one code): quantise each distinct code once.
    unique, inverse = np.unique(codes.ravel(), return_inverse=True)
    words = codebook.assign(census_bits(unique, patch=5))[inverse]
    word_type = np.uint8 if codebook.n_words <= 256 else np.intp
    return grid_histogram(words.astype(word_type).reshape(codes.shape), offset=2,
                          shape=image.shape[:2], levels=levels, n_words=codebook.n_words)
