import numpy as np
import pytest
from features_scenes import scene

from pliss.errors import PlissInputError
from pliss.features import census_transform, centrist3_histogram, centrist5_histogram
from pliss.features.census import census_bits
from pliss.features.codebook import learn_codebook
from pliss.features.images import to_grey_u8
from pliss.features.pyramid import pyramid_levels


def brute_force_census(grey, patch):
    """Loop over pixels and neighbours: bit 1 where centre >= neighbour, top-left first (MSB)."""
    r = patch // 2
    height, width = grey.shape
    out = np.zeros((height - 2 * r, width - 2 * r), np.int64)
    for i in range(r, height - r):
        for j in range(r, width - r):
            code = 0
            for dy in range(-r, r + 1):
                for dx in range(-r, r + 1):
                    if dy == 0 and dx == 0:
                        continue
                    code = (code << 1) | int(grey[i, j] >= grey[i + dy, j + dx])
            out[i - r, j - r] = code
    return out


@pytest.mark.parametrize("patch", [3, 5])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_census_equals_brute_force_loop(patch, seed):
    rng = np.random.default_rng(seed)
    # few grey levels, so equal neighbours (the >= case) are common
    grey = rng.integers(0, 4, size=(13, 17)).astype(np.uint8)
    codes = census_transform(grey, patch=patch)
    assert codes.shape == (13 - patch + 1, 17 - patch + 1)  # border pixels have no code
    assert codes.dtype == (np.uint8 if patch == 3 else np.uint32)
    np.testing.assert_array_equal(codes.astype(np.int64), brute_force_census(grey, patch))


@pytest.mark.parametrize("patch", [3, 5])
def test_census_of_float_image_equals_brute_force(patch):
    grey = np.random.default_rng(3).random((9, 11)).astype(np.float32)
    np.testing.assert_array_equal(
        census_transform(grey, patch=patch).astype(np.int64), brute_force_census(grey, patch)
    )


def test_census_hand_cases():
    ramp = np.array([[1, 2, 3], [4, 5, 6], [7, 8, 9]], np.uint8)
    assert census_transform(ramp)[0, 0] == 0b11110000
    assert census_transform(np.full((3, 3), 7, np.uint8))[0, 0] == 255  # all equal: all bits set
    assert census_transform(np.full((5, 5), 7, np.uint8), patch=5)[0, 0] == 2**24 - 1


def test_census_bits_round_trip():
    codes = np.array([0, 1, 2**23, 2**24 - 1, 0xA5A5A5], np.uint32)
    bits = census_bits(codes, patch=5)
    assert bits.shape == (5, 24)
    weights = 2 ** np.arange(23, -1, -1, dtype=np.int64)
    np.testing.assert_array_equal(bits.astype(np.int64) @ weights, codes)


def test_centrist3_histogram_counts_and_cells():
    rng = np.random.default_rng(4)
    image = scene(rng, 50, 70)
    for levels in (0, 1, 2):
        histogram = centrist3_histogram(image, levels=levels)
        assert histogram.dtype == np.int64 and histogram.shape == (4**levels * 256,)
        assert histogram.sum() == 48 * 68
    # level 0 is the plain histogram of the codes
    codes = census_transform(to_grey_u8(image))
    np.testing.assert_array_equal(
        centrist3_histogram(image, levels=0), np.bincount(codes.ravel(), minlength=256)
    )
    # level 1, top-left cell: pixels with centre row < 25 and col < 35, i.e. rows 1..24, cols 1..34
    top_left = centrist3_histogram(image, levels=1)[:256]
    np.testing.assert_array_equal(top_left, np.bincount(codes[:24, :34].ravel(), minlength=256))


def test_centrist5_words_are_nearest_in_hamming_distance():
    rng = np.random.default_rng(5)
    images = [scene(rng, 40, 48) for _ in range(3)]
    bits = np.concatenate([census_bits(census_transform(im.mean(axis=2)), patch=5)
                           for im in images])
    codebook = learn_codebook(bits, kind="centrist5", n_words=16, rng=0)
    histogram = centrist5_histogram(images[0], codebook, levels=1)
    assert histogram.shape == (4 * 16,) and histogram.sum() == 36 * 44
    # oracle: brute-force nearest centre of every pixel's bit vector, same cells
    codes = census_transform(to_grey_u8(images[0]), patch=5)
    vectors = census_bits(codes, patch=5).astype(np.float64)
    distances = ((vectors[:, None, :] - codebook.centres[None].astype(np.float64)) ** 2).sum(-1)
    words = distances.argmin(axis=1).reshape(codes.shape)
    rows = (np.arange(codes.shape[0]) + 2.5) * 2 // 40
    cols = (np.arange(codes.shape[1]) + 2.5) * 2 // 48
    cells = (rows[:, None] * 2 + cols[None, :]).astype(int)
    expected = np.bincount((cells * 16 + words).ravel(), minlength=64)
    np.testing.assert_array_equal(histogram, expected)


def test_census_rejects_bad_patch_and_small_images():
    with pytest.raises(PlissInputError, match="patch"):
        census_transform(np.zeros((9, 9)), patch=4)
    with pytest.raises(PlissInputError, match="at least 5x5"):
        census_transform(np.zeros((4, 9)), patch=5)
    with pytest.raises(PlissInputError, match="at least 3x3"):
        centrist3_histogram(np.zeros((2, 9), np.uint8))


def test_coarser_levels_of_a_deep_pyramid_equal_shallower_extractions():
    image = scene(np.random.default_rng(6), 61, 77)
    deep = centrist3_histogram(image, levels=3)
    pyramid = pyramid_levels(deep, levels=3, n_words=256)
    for level in range(3):
        np.testing.assert_array_equal(pyramid[level].ravel(),
                                      centrist3_histogram(image, levels=level))


def test_one_frame_of_any_dtype_gives_one_histogram():
    """CENTRIST on 8-bit grey whatever the frame's type: a model trained on PNGs reads a
    camera's 16-bit or float frames alike (ties of flat walls are not broken by rounding)."""
    rng = np.random.default_rng(4)
    frame = rng.integers(0, 256, (40, 52, 3), dtype=np.uint8)
    frame[:, :20] = 128  # a flat wall: all ties
    as_float = frame / 255.0
    as_uint16 = frame.astype(np.uint16) * 257
    reference = centrist3_histogram(frame)
    for other in (as_float, as_uint16, as_float.astype(np.float32)):
        np.testing.assert_array_equal(centrist3_histogram(other), reference)
    grey = frame[..., 0]
    np.testing.assert_array_equal(centrist3_histogram(grey / 255.0), centrist3_histogram(grey))


def test_a_12_bit_frame_gives_one_histogram_as_an_array_or_a_file(tmp_path):
    """A camera's 12-bit frame in 16-bit words is read as a 16-bit file is, by its own
    largest value (dividing by 257 had left it 14 grey levels), in grey and in colour."""
    from pliss.features.images import to_rgb_float
    from pliss.io.image_file import read_image_file, write_image_file

    rng = np.random.default_rng(5)
    frame = (rng.integers(0, 256, (40, 52, 3)) * 16).astype(np.uint16)  # 12 bits
    write_image_file(tmp_path / "frame.png", frame[..., ::-1])  # OpenCV's BGR
    read = read_image_file(tmp_path / "frame.png")
    assert read.dtype == np.uint8 and len(np.unique(read)) > 200
    np.testing.assert_array_equal(centrist3_histogram(frame, levels=1),
                                  centrist3_histogram(read, levels=1))
    np.testing.assert_array_equal(to_rgb_float(frame), to_rgb_float(read))
