"""Synthetic indoor-like images for the feature tests: flat walls, rectangles, mild noise."""

import cv2
import numpy as np


def scene(rng: np.random.Generator, height: int = 96, width: int = 128) -> np.ndarray:
    """``(height, width, 3)`` uint8 RGB: a shaded background, 12 coloured boxes, sensor noise."""
    image = np.empty((height, width, 3), np.float32)
    image[:] = rng.random(3) * 0.5
    image += np.linspace(0.0, 0.2, width, dtype=np.float32)[None, :, None]
    for _ in range(12):
        y0, x0 = rng.integers(0, height), rng.integers(0, width)
        y1, x1 = y0 + rng.integers(4, height // 2), x0 + rng.integers(4, width // 2)
        image[y0:y1, x0:x1] = rng.random(3)
    texture = cv2.GaussianBlur(rng.normal(size=(height, width, 3)).astype(np.float32), (0, 0), 1.5)
    image += 0.05 * texture + 0.02 * rng.normal(size=(height, width, 3)).astype(np.float32)
    return (np.clip(image, 0.0, 1.0) * 255).astype(np.uint8)
