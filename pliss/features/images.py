"""Image input for the feature extractors: checks, grey and colour conversion, resizing, files.

Every extractor accepts the same images: ``(H, W)`` grey or ``(H, W, 3)`` RGB (``(H, W, 1)`` is
read as grey, ``(H, W, 4)`` RGBA as its RGB), of dtype ``uint8`` (0-255), ``uint16`` (scaled
by the frame's own largest value, as a 16-bit file is read) or float in ``[0, 1]``. Floats
outside ``[0, 1]`` are refused rather than guessed at (divide 0-255 floats by 255). Inputs are
never modified.

Resizing policy (used by :class:`pliss.features.FeatureExtractor`, not by the per-kind functions,
which work at the size they are given): images whose longer side exceeds ``max_side`` pixels are
shrunk with area averaging (``cv2.INTER_AREA``), keeping the aspect ratio, so that the longer side
is ``max_side``; smaller images are never enlarged. Frames of one recording share a size, so their
histograms count comparable numbers of words.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from pliss.errors import PlissInputError
from pliss.io import images as image_folders
from pliss.io.image_file import eight_bit, read_image_file
from pliss.io.images import IMAGE_SUFFIXES

_FLOAT_SLACK = 1e-6  # rounding slack accepted around [0, 1]


def check_image(
    image, *, min_size: int = 1, name: str = "image", source: str | None = None
) -> np.ndarray:
    """Check an image and return it as ``(H, W)`` or ``(H, W, 3)`` (a view when possible).

    Parameters
    ----------
    image : (H, W), (H, W, 1), (H, W, 3) or (H, W, 4) array, uint8, uint16 or float in [0, 1]
        RGB (RGBA: the alpha channel is dropped, as an RGBA file is read).
    min_size : int
        Smallest allowed height and width in pixels (the extractor's patch size).
    name, source : str
        Argument name and file, used in error messages.

    Raises
    ------
    PlissInputError
        Wrong type, shape or dtype, empty, smaller than ``min_size``, NaN or out of range.
    """
    if not isinstance(image, np.ndarray):
        raise PlissInputError(
            f"{name}: expected a numpy array, got {type(image).__name__}", source=source
        )
    if image.ndim == 3 and image.shape[2] == 1:
        image = image[:, :, 0]
    if image.ndim == 3 and image.shape[2] == 4:
        image = image[:, :, :3]
    if image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] != 3):
        raise PlissInputError(
            f"{name}: expected shape (H, W), (H, W, 3) or (H, W, 4), got {image.shape}",
            source=source,
        )
    if image.size == 0:
        raise PlissInputError(f"{name}: the image is empty (shape {image.shape})", source=source)
    if min(image.shape[:2]) < min_size:
        raise PlissInputError(
            f"{name}: expected at least {min_size}x{min_size} pixels (one patch), got "
            f"{image.shape[1]}x{image.shape[0]} (width x height)",
            source=source,
        )
    if image.dtype.kind == "f":
        low, high = float(np.min(image)), float(np.max(image))
        if not (np.isfinite(low) and np.isfinite(high)):
            where = tuple(int(i) for i in np.argwhere(~np.isfinite(image))[0])
            raise PlissInputError(
                f"{name}: expected finite values, got {image[where]} at index {where}",
                source=source,
            )
        if low < -_FLOAT_SLACK or high > 1 + _FLOAT_SLACK:
            raise PlissInputError(
                f"{name}: float images must lie in [0, 1], got values in [{low:g}, {high:g}] "
                "(divide 0-255 data by 255)",
                source=source,
            )
    elif image.dtype not in (np.uint8, np.uint16):
        raise PlissInputError(
            f"{name}: expected dtype uint8, uint16 or float, got {image.dtype}", source=source
        )
    return image


def to_grey_u8(image: np.ndarray) -> np.ndarray:
    """``(H, W)`` uint8 grey (ITU-R 601 luma) of a checked image; a 16-bit one scaled by its
    own largest value first, as a 16-bit file is read (``eight_bit``), so a frame gives one
    histogram whether it comes as a file or as an array."""
    if image.dtype == np.uint16:
        image = eight_bit(image)
    elif image.dtype.kind == "f":
        image = np.clip(image * 255.0 + 0.5, 0, 255).astype(np.uint8)
    if image.ndim == 3:
        image = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2GRAY)
    return image


def to_rgb_float(image: np.ndarray) -> np.ndarray:
    """``(H, W, 3)`` float32 RGB in [0, 1] of a checked image (grey is replicated; 16-bit as
    :func:`to_grey_u8` reads it)."""
    if image.dtype == np.uint16:
        image = eight_bit(image)
    scale = 1.0 / 255.0 if image.dtype == np.uint8 else 1.0
    rgb = image.astype(np.float32) * np.float32(scale)
    if rgb.ndim == 2:
        rgb = cv2.cvtColor(rgb, cv2.COLOR_GRAY2RGB)
    return rgb


def limit_size(image: np.ndarray, max_side: int | None) -> np.ndarray:
    """Shrink ``image`` so its longer side is at most ``max_side`` (INTER_AREA), never enlarge."""
    height, width = image.shape[:2]
    if max_side is None or max(height, width) <= max_side:
        return image
    factor = max_side / max(height, width)
    size = (max(1, round(width * factor)), max(1, round(height * factor)))
    source = image.astype(np.float32) if image.dtype.kind == "f" else image
    return cv2.resize(np.ascontiguousarray(source), size, interpolation=cv2.INTER_AREA)


def read_image(path: str | os.PathLike) -> np.ndarray:
    """Read an image file as ``(H, W, 3)`` uint8 RGB, or raise naming the file."""
    path = Path(path)
    if not path.is_file():
        raise PlissInputError("expected an image file, found none", source=str(path))
    return read_image_file(path)


def list_images(folder: str | os.PathLike) -> list[Path]:
    """Image files directly in ``folder``, ``img2`` before ``img10``; raise if there are none."""
    folder = Path(folder)
    if not folder.is_dir():
        raise PlissInputError("expected a folder of images", source=str(folder))
    files = image_folders.list_images(folder)
    if not files:
        raise PlissInputError(
            f"no image files ({', '.join(IMAGE_SUFFIXES)}) in the folder", source=str(folder)
        )
    return files
