"""The one image-file reader: any file name, and what arrived when a file gives no image."""

from __future__ import annotations

import os

import cv2
import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.image_file import decode_image, read_image_file
from pliss.io.images import list_images


def _texture(shape=(24, 32, 3), seed=0):
    return (np.random.default_rng(seed).random(shape) * 255).astype(np.uint8)


def test_a_file_name_that_is_not_utf8_is_read(tmp_path):
    name = os.fsdecode(b"caf\xe9.png")  # Latin-1 bytes: cv2.imread crashed on them
    path = tmp_path / name
    image = _texture()
    assert cv2.imwrite(str(tmp_path / "plain.png"), image)
    path.write_bytes((tmp_path / "plain.png").read_bytes())
    assert np.array_equal(read_image_file(path), cv2.cvtColor(image, cv2.COLOR_BGR2RGB))


def test_a_dark_16_bit_image_keeps_its_detail(tmp_path):
    dark = (np.random.default_rng(1).random((24, 32)) * 1000).astype(np.uint16)
    cv2.imwrite(str(tmp_path / "dark.png"), dark)
    image = read_image_file(tmp_path / "dark.png")
    assert image.dtype == np.uint8 and image.max() == 255
    assert len(np.unique(image)) > 200  # cv2.IMREAD_COLOR kept the top 8 bits: 4 levels


@pytest.mark.parametrize("make, reason", [
    (lambda p: p.write_bytes(b""), r"an empty file \(0 bytes\)"),
    (lambda p: p.write_text("not an image"), r"not an image OpenCV decodes \(the file begins "
                                             r"b'not an i'\)"),
    (lambda p: (cv2.imwrite(str(p), _texture((120, 160, 3))),
                p.write_bytes(p.read_bytes()[: len(p.read_bytes()) // 2])),
     r"truncated: the file ends before its image does"),
])
def test_a_file_that_gives_no_image_says_what_arrived(tmp_path, make, reason):
    path = tmp_path / "x.png"
    make(path)
    with pytest.raises(PlissInputError, match=r"x.png: cannot read as an image: " + reason):
        read_image_file(path)


def test_a_truncated_jpeg_and_a_float_image_are_named(tmp_path):
    jpeg = tmp_path / "x.jpg"
    cv2.imwrite(str(jpeg), _texture((120, 160, 3)))
    jpeg.write_bytes(jpeg.read_bytes()[:-200])
    assert decode_image(jpeg) == (None, "truncated: the file ends before its image does")
    tiff = tmp_path / "x.tif"
    cv2.imwrite(str(tiff), np.random.default_rng(0).random((8, 8, 3)).astype(np.float32))
    assert decode_image(tiff)[1] == "float32 pixels; expected 8- or 16-bit integers"


def test_a_broken_link_among_the_images_is_named(tmp_path):
    cv2.imwrite(str(tmp_path / "a.png"), _texture())
    (tmp_path / "b.png").symlink_to(tmp_path / "gone.png")
    with pytest.raises(PlissInputError, match=r"b.png: a link to nothing"):
        list_images(tmp_path)
