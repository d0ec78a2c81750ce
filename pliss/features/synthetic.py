"""Synthetic indoor-like images with known structure, shared by tests, docs and benchmarks."""

from __future__ import annotations

import cv2
import numpy as np

from pliss.validation import SeedLike, as_generator


def synthetic_scene(rng: SeedLike = None, height: int = 96, width: int = 128, *,
                    n_boxes: int = 12) -> np.ndarray:
    """A shaded wall with coloured boxes, fine texture and sensor noise.

    Parameters
    ----------
    rng : int or numpy.random.Generator, optional
    height, width : int
        Image size in pixels.
    n_boxes : int
        Number of coloured rectangles.

    Returns
    -------
    (height, width, 3) uint8 RGB
    """
    rng = as_generator(rng)
    image = np.empty((height, width, 3), np.float32)
    image[:] = rng.random(3) * 0.5
    image += np.linspace(0.0, 0.2, width, dtype=np.float32)[None, :, None]
    for _ in range(n_boxes):
        y0, x0 = rng.integers(0, height), rng.integers(0, width)
        y1, x1 = y0 + rng.integers(4, height // 2), x0 + rng.integers(4, width // 2)
        image[y0:y1, x0:x1] = rng.random(3)
    texture = cv2.GaussianBlur(rng.normal(size=(height, width, 3)).astype(np.float32), (0, 0), 1.5)
    image += 0.05 * texture + 0.02 * rng.normal(size=(height, width, 3)).astype(np.float32)
    return (np.clip(image, 0.0, 1.0) * 255).astype(np.uint8)
