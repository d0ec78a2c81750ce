"""Dense SIFT: OpenCV SIFT descriptors of 16x16-pixel patches on an 8-pixel grid.

Patch grid: patches ``[y, y + 16) x [x, x + 16)`` with ``x, y`` multiples of the step, every patch
inside the image, so a W x H image has ``((W - 16) // 8 + 1) * ((H - 16) // 8 + 1)`` descriptors
(39 x 29 = 1131 at 320x240). A patch's centre is ``(y + 8, x + 8)`` in continuous pixel
coordinates (pixel ``(r, c)`` spans ``[r, r + 1)``); OpenCV's keypoint, whose integer
coordinates are pixel centres, sits at ``(x + 7.5, y + 7.5)``.

Keypoint size. OpenCV's SIFT builds its 4x4 grid of histogram cells from cells
``3 * size / 2`` pixels wide, so a descriptor spans ``6 * size`` pixels (size 16 covers 96 px).
Measured with a one-pixel line swept across a keypoint: at size 16 the line moves from one
column of cells to the next at offsets -24, 0 and +24 px; at size 16/6 at -4, 0 and +4 px. A
16-pixel patch therefore needs ``size = 16 / 6 ≈ 2.67``. (Trilinear interpolation, the
Gaussian window and the first layer's blur below let pixels beyond the patch contribute: a
column flipped 2 px outside moves the descriptor 75 % as much as the patch's edge column, 4 px
outside 29 %, 6 px 3 %, 10 px not at all.)

Every descriptor with a gradient is normalised (clipped at 0.2, normalised again), so a nearly
flat patch (a bare wall's sensor noise) reaches a descriptor of full length, as a textured one
does; Lazebnik's reference code normalises only descriptors above a minimum length and leaves
flat patches near zero, one word between them.

Orientation is fixed at 0 (upright dense SIFT: keypoints have no dominant orientation). OpenCV
computes descriptors on its first pyramid layer, the image blurred to sigma 1.6, which at this
size is the scale the descriptor belongs to (sigma = size / 2 ≈ 1.33). OpenCV's SIFT takes 8-bit
images only, so other inputs are rounded to uint8 grey first.
"""

from __future__ import annotations

from functools import lru_cache

import cv2
import numpy as np

from pliss.features.codebook import Codebook, check_codebook
from pliss.features.images import check_image, to_grey_u8
from pliss.features.pyramid import check_levels, point_histogram

PATCH = 16  # pixels per patch side
STEP = 8  # grid spacing in pixels
SIZE_PER_PATCH = 1.0 / 6.0  # OpenCV keypoint size per pixel of patch width (measured, see above)
DESCRIPTOR_WIDTH = 128


def grid_shape(shape: tuple[int, int], *, patch: int = PATCH, step: int = STEP) -> tuple[int, int]:
    """``(rows, cols)`` of the patch grid on an ``(H, W)`` image (0 when smaller than a patch)."""
    height, width = shape[:2]
    return (max(0, (height - patch) // step + 1), max(0, (width - patch) // step + 1))


def grid_centres(shape: tuple[int, int], *, patch: int = PATCH, step: int = STEP) -> np.ndarray:
    """``(N, 2)`` float patch centres ``(row, col)`` in continuous pixel coordinates, row-major."""
    n_rows, n_cols = grid_shape(shape, patch=patch, step=step)
    rows = np.arange(n_rows) * step + patch / 2
    cols = np.arange(n_cols) * step + patch / 2
    return np.stack(np.meshgrid(rows, cols, indexing="ij"), axis=-1).reshape(-1, 2)


@lru_cache(maxsize=16)
def grid_keypoints(shape: tuple[int, int]) -> tuple:
    """The OpenCV keypoints of the patch grid (cached per image shape)."""
    size = PATCH * SIZE_PER_PATCH
    return tuple(
        cv2.KeyPoint(float(col - 0.5), float(row - 0.5), size, 0.0)
        for row, col in grid_centres(shape)
    )


@lru_cache(maxsize=1)
def _sift():
    return cv2.SIFT_create()


def dense_sift(image: np.ndarray) -> np.ndarray:
    """SIFT descriptors of every grid patch.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8, uint16 or float in [0, 1]
        At least 16x16 pixels.

    Returns
    -------
    (N, 128) float32
        One row per patch, in the row-major order of :func:`grid_centres`; OpenCV's scaling
        (entries 0-255 after its normalisation and clipping).

    Examples
    --------
    >>> import numpy as np
    >>> dense_sift(np.zeros((240, 320), np.uint8)).shape
    (1131, 128)
    """
    image = check_image(image, min_size=PATCH)
    grey = to_grey_u8(image)
    keypoints = grid_keypoints(grey.shape)
    computed, descriptors = _sift().compute(grey, keypoints)
    if descriptors is None or len(computed) != len(keypoints):  # pragma: no cover - OpenCV contract
        raise RuntimeError(f"OpenCV SIFT returned {len(computed)} of {len(keypoints)} descriptors")
    return descriptors


def sift_histogram(image: np.ndarray, codebook: Codebook, *, levels: int = 1) -> np.ndarray:
    """Dense-SIFT spatial-pyramid histogram.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8, uint16 or float in [0, 1]
        At least 16x16 pixels.
    codebook : Codebook
        K words over 128-D SIFT descriptors.
    levels : int
        Finest pyramid level V.

    Returns
    -------
    (4^V K,) int64
        Finest-level cells in row-major order, K bins each; sums to the number of patches.
    """
    levels = check_levels(levels)
    codebook = check_codebook(codebook, kind="sift", width=DESCRIPTOR_WIDTH)
    descriptors = dense_sift(image)
    centres = grid_centres(image.shape[:2])
    words = codebook.assign(descriptors)
    return point_histogram(words, centres[:, 0], centres[:, 1], image.shape[:2], levels=levels,
                           n_words=codebook.n_words)
