"""The one reader (and writer) of image files: bytes first, then OpenCV's decoder.

Reading the bytes with NumPy (not ``cv2.imread``) opens any file name the file system holds,
undecodable ones included, and lets a failure say what arrived: an empty file, bytes no
decoder takes, a PNG or JPEG cut short (OpenCV would fill the missing rows with grey), a
depth PLISS does not use. 16-bit images are scaled to 8 bits by their own largest value, so
a dark 16-bit frame keeps its detail.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from pliss.errors import PlissInputError

_PNG, _JPEG = b"\x89PNG\r\n\x1a\n", b"\xff\xd8"


def decode_image(path: str | os.PathLike) -> tuple[np.ndarray | None, str]:
    """``(image (H, W, 3) uint8 RGB, "")``, or ``(None, why)`` when the file gives no image."""
    try:
        data = np.fromfile(Path(path), dtype=np.uint8)
    except OSError as exc:
        return None, f"cannot read ({exc.strerror or exc})"
    if data.size == 0:
        return None, "an empty file (0 bytes)"
    head, tail = bytes(data[:8]), bytes(data[-1024:])
    if (head.startswith(_PNG) and b"IEND" not in tail[-12:]) or (
            head.startswith(_JPEG) and b"\xff\xd9" not in tail):
        return None, "truncated: the file ends before its image does"
    image = cv2.imdecode(data, cv2.IMREAD_ANYDEPTH | cv2.IMREAD_COLOR)
    if image is None or image.size == 0:
        return None, f"not an image OpenCV decodes (the file begins {head!r})"
    if image.dtype == np.uint16:
        image = eight_bit(image)
    if image.dtype != np.uint8:
        return None, f"{image.dtype} pixels; expected 8- or 16-bit integers"
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB), ""


def eight_bit(values: np.ndarray) -> np.ndarray:
    """16-bit ``values`` as uint8, scaled by their own largest value (a dark frame keeps its
    detail): the one rule for every 16-bit image, file or message."""
    return np.round(values * (255.0 / max(float(values.max()), 1.0))).astype(np.uint8)


def read_image_file(path: str | os.PathLike) -> np.ndarray:
    """:func:`decode_image`, raising naming the file when it gives no image."""
    image, why = decode_image(path)
    if image is None:
        raise PlissInputError(f"cannot read as an image: {why}", source=str(path))
    return image


def write_image_file(path: str | os.PathLike, pixels: np.ndarray, params=()) -> None:
    """Encode ``pixels`` (OpenCV's channel order) in the format ``path``'s suffix names and
    write the bytes with Python, so a failed write is an ``OSError`` that says why (a full
    disk) rather than ``cv2.imwrite``'s bare False.

    Parameters
    ----------
    path : path-like
        The file (``.png``, ``.pgm``, ...).
    pixels : (H, W) or (H, W, 3) uint8
    params : sequence of int
        OpenCV's encoder flags (``cv2.IMWRITE_PNG_COMPRESSION``, level, ...).
    """
    path = Path(path)
    ok, data = cv2.imencode(path.suffix, pixels, list(params))
    if not ok:
        raise PlissInputError(f"OpenCV cannot encode a {pixels.shape} {pixels.dtype} image as "
                              f"{path.suffix}", source=str(path))
    path.write_bytes(data.tobytes())
