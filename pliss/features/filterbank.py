"""The 17-D texture filter bank and texton histograms.

Reading of the paper. PLISS (section VI) names "the 17-dimensional Leung-Malik filter bank", but
the Leung-Malik bank has 48 filters. The 17-D bank that fits the description is the one of Winn,
Criminisi and Minka (ICCV 2005), also used by TextonBoost, on CIE Lab images:

- Gaussians, sigma = 1, 2, 4, on each of L, a and b (9 responses);
- Laplacians of Gaussian, sigma = 1, 2, 4, 8, on L (4);
- first derivatives of Gaussian in x and in y, sigma = 2, 4, on L (4).

Decisions where the papers are silent:

- Derivative responses are scale-normalised (``sigma * dG``, ``sigma^2 * LoG``) so every response
  is in units of the Lab channels and responses at different scales are comparable.
- 1-D kernels are sampled on ``[-ceil(3 sigma), ceil(3 sigma)]`` and moment-normalised, so the
  responses are exact on low-order polynomials despite truncation: the Gaussian sums to 1, the
  derivative kernel gives exactly the slope of a linear ramp, the second-derivative kernel gives 0
  on a ramp and exactly 2 on ``x^2``. The Laplacian is the sum of two separable filters.
- Borders reflect without repeating the edge pixel (OpenCV's ``BORDER_REFLECT_101``).
- Lab from RGB in [0, 1] by OpenCV (D65): L in [0, 100], a and b roughly in [-127, 127].
- Textons are k-means centres (K = 256) of the 17-D responses standardised per dimension
  (see :mod:`pliss.features.codebook`); every pixel gets a texton.
"""

from __future__ import annotations

import math
from functools import cache

import cv2
import numpy as np

from pliss.features.codebook import Codebook, check_codebook
from pliss.features.images import check_image, to_rgb_float
from pliss.features.pyramid import check_levels, grid_histogram

GAUSSIAN_SIGMAS = (1.0, 2.0, 4.0)
LOG_SIGMAS = (1.0, 2.0, 4.0, 8.0)
DERIVATIVE_SIGMAS = (2.0, 4.0)
FILTER_NAMES = (
    *(f"gauss{s:g}_{c}" for s in GAUSSIAN_SIGMAS for c in "Lab"),
    *(f"log{s:g}_L" for s in LOG_SIGMAS),
    *(f"d{axis}{s:g}_L" for s in DERIVATIVE_SIGMAS for axis in "xy"),
)
N_FILTERS = len(FILTER_NAMES)  # 17
MIN_SIZE = 2  # reflection at the border needs two pixels


@cache
def gaussian_kernels(sigma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Moment-normalised 1-D Gaussian, first- and second-derivative kernels.

    Parameters
    ----------
    sigma : float
        Standard deviation in pixels.

    Returns
    -------
    gauss, first, second : (2 ceil(3 sigma) + 1,) float32
        Correlation kernels (tap ``k`` weighs the pixel at offset ``+k``) with ``sum(gauss) = 1``,
        ``sum(k * first) = 1``, ``sum(second) = 0`` and ``sum(k^2 / 2 * second) = 1``.
    """
    radius = max(1, math.ceil(3 * sigma))
    k = np.arange(-radius, radius + 1, dtype=np.float64)
    gauss = np.exp(-0.5 * (k / sigma) ** 2)
    gauss /= gauss.sum()
    first = k * gauss
    first /= (k * first).sum()
    m2, m4 = (k**2 * gauss).sum(), (k**4 * gauss).sum()
    second = 2.0 * (k**2 - m2) * gauss / (m4 - m2**2)
    return tuple(np.asarray(kernel, np.float32).reshape(-1, 1) for kernel in (gauss, first, second))


def _separable(image: np.ndarray, along_x: np.ndarray, along_y: np.ndarray) -> np.ndarray:
    return cv2.sepFilter2D(image, cv2.CV_32F, along_x, along_y, borderType=cv2.BORDER_REFLECT_101)


def lab_filter_bank(lab: np.ndarray) -> np.ndarray:
    """The 17 responses of a CIE Lab image.

    Parameters
    ----------
    lab : (H, W, 3) float32
        L, a, b channels.

    Returns
    -------
    (H, W, 17) float32
        Responses in the order of :data:`FILTER_NAMES`.
    """
    out = np.empty((*lab.shape[:2], N_FILTERS), np.float32)
    lightness = np.ascontiguousarray(lab[:, :, 0])
    for i, sigma in enumerate(GAUSSIAN_SIGMAS):
        gauss, _, _ = gaussian_kernels(sigma)
        out[:, :, 3 * i : 3 * i + 3] = _separable(lab, gauss, gauss)
    for i, sigma in enumerate(LOG_SIGMAS):
        gauss, _, second = gaussian_kernels(sigma)
        log = _separable(lightness, second, gauss)
        log += _separable(lightness, gauss, second)
        out[:, :, 9 + i] = log * np.float32(sigma**2)
    for i, sigma in enumerate(DERIVATIVE_SIGMAS):
        gauss, first, _ = gaussian_kernels(sigma)
        out[:, :, 13 + 2 * i] = _separable(lightness, first, gauss) * np.float32(sigma)
        out[:, :, 14 + 2 * i] = _separable(lightness, gauss, first) * np.float32(sigma)
    return out


def filter_bank(image: np.ndarray) -> np.ndarray:
    """The 17 responses of an image (converted to CIE Lab first).

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8, uint16 or float in [0, 1]
        RGB or grey (grey has a = b = 0).

    Returns
    -------
    (H, W, 17) float32

    Examples
    --------
    >>> import numpy as np
    >>> responses = filter_bank(np.full((8, 8, 3), 0.5, np.float32))  # flat grey
    >>> responses.shape, bool(np.abs(responses[:, :, 9:]).max() < 1e-3)  # no edges, no blobs
    ((8, 8, 17), True)
    """
    image = check_image(image, min_size=MIN_SIZE)
    lab = cv2.cvtColor(to_rgb_float(image), cv2.COLOR_RGB2Lab)
    return lab_filter_bank(lab)


def texton_descriptors(image: np.ndarray) -> np.ndarray:
    """Per-pixel responses ``(H * W, 17)`` float32, row-major (for codebook learning)."""
    return filter_bank(image).reshape(-1, N_FILTERS)


def texton_histogram(image: np.ndarray, codebook: Codebook, *, levels: int = 1) -> np.ndarray:
    """Texton spatial-pyramid histogram: every pixel's 17-D response quantised by ``codebook``.

    Parameters
    ----------
    image : (H, W) or (H, W, 3) uint8, uint16 or float in [0, 1]
    codebook : Codebook
        K textons over the 17-D responses.
    levels : int
        Finest pyramid level V.

    Returns
    -------
    (4^V K,) int64
        Sums to H * W.
    """
    levels = check_levels(levels)
    codebook = check_codebook(codebook, kind="texton", width=N_FILTERS)
    responses = filter_bank(image)
    words = codebook.assign(responses.reshape(-1, N_FILTERS))
    word_type = np.uint8 if codebook.n_words <= 256 else np.intp
    return grid_histogram(words.astype(word_type).reshape(responses.shape[:2]), offset=0,
                          shape=responses.shape[:2], levels=levels, n_words=codebook.n_words)
