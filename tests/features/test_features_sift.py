import cv2
import numpy as np
import pytest
from features_scenes import scene

from pliss.errors import PlissInputError
from pliss.features import dense_sift, sift_histogram
from pliss.features.codebook import learn_codebook
from pliss.features.dense_sift import SIZE_PER_PATCH, grid_centres, grid_shape


@pytest.mark.parametrize(
    ("width", "height", "expected"),
    [(320, 240, 39 * 29), (640, 480, 79 * 59), (16, 16, 1), (23, 16, 1), (24, 31, 2 * 2),
     (100, 37, 3 * 11)],
)
def test_descriptor_grid_count(width, height, expected):
    assert grid_shape((height, width))[0] * grid_shape((height, width))[1] == expected
    image = np.zeros((height, width), np.uint8)
    descriptors = dense_sift(image)
    assert descriptors.shape == (expected, 128) and descriptors.dtype == np.float32
    centres = grid_centres((height, width))
    assert len(centres) == expected
    # every 16x16 patch lies inside the image, on an 8-pixel grid
    assert centres.min() >= 8 and (centres[:, 0] <= height - 8).all()
    assert (centres[:, 1] <= width - 8).all() and ((centres - 8) % 8 == 0).all()


def test_keypoint_size_is_a_sixth_of_the_covered_width():
    """A line swept across a keypoint changes cell column every 1.5 * size px (4 px at 16/6)."""
    sift = cv2.SIFT_create()

    def column_cell(offset, size):
        image = np.zeros((200, 200), np.uint8)
        image[95:105, 100 + offset] = 255
        _, d = sift.compute(image, [cv2.KeyPoint(100.0, 100.0, size, 0.0)])
        return int(np.argmax(d.reshape(4, 4, 8).sum(axis=(0, 2))))

    size = 16 * SIZE_PER_PATCH
    offsets = (-7, -5, -3, -1, 2, 4, 6, 7)
    assert [column_cell(dx, size) for dx in offsets] == [0, 0, 1, 1, 2, 2, 3, 3]
    assert [column_cell(dx, 16.0) for dx in (-30, -20, 10, 30)] == [0, 1, 2, 3]  # 96 px wide


def test_descriptors_invariant_to_brightness_offset():
    image = scene(np.random.default_rng(0), 64, 80)
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.int16)
    grey = (grey * 0.6 + 30).astype(np.uint8)  # within [30, 183]: room for the offset
    shifted = grey + np.uint8(50)
    a, b = dense_sift(grey), dense_sift(shifted)
    assert np.abs(a).sum() > 0
    np.testing.assert_allclose(a, b, atol=1.0)  # OpenCV rounds entries to integers


def test_sift_histogram_counts_patches():
    rng = np.random.default_rng(1)
    images = [scene(rng, 64, 80) for _ in range(3)]
    codebook = learn_codebook(np.concatenate([dense_sift(i) for i in images]), kind="sift",
                              n_words=8, rng=0)
    histogram = sift_histogram(images[0], codebook, levels=1)
    assert histogram.dtype == np.int64 and histogram.shape == (4 * 8,)
    assert histogram.sum() == 7 * 9
    words = codebook.assign(dense_sift(images[0]))
    np.testing.assert_array_equal(sift_histogram(images[0], codebook, levels=0),
                                  np.bincount(words, minlength=8))
    # float and uint8 versions of one image give the same words
    np.testing.assert_array_equal(sift_histogram(images[0] / 255.0, codebook), histogram)


def test_sift_refuses_small_image():
    with pytest.raises(PlissInputError, match=r"at least 16x16.*15x20"):
        dense_sift(np.zeros((20, 15), np.uint8))
