"""Synthetic indoor-like images for the feature tests (the library's own generator)."""

from pliss.features.synthetic import synthetic_scene


def scene(rng, height: int = 96, width: int = 128):
    """``(height, width, 3)`` uint8 RGB with 12 coloured boxes."""
    return synthetic_scene(rng, height, width, n_boxes=12)
