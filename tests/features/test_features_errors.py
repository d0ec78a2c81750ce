"""Bad input: each error names the file or argument and says what was expected."""

import numpy as np
import pytest

from pliss.cli import main
from pliss.errors import PlissInputError
from pliss.features import FeatureExtractor, centrist3_histogram, save_codebook, texton_histogram
from pliss.features.codebook import Codebook
from pliss.features.extract import ImageSource, extract_histograms
from pliss.features.images import read_image


def codebook(kind, width, k=4, source=None):
    return Codebook(kind, np.random.default_rng(0).random((k, width), np.float32),
                    np.zeros(width, np.float32), np.ones(width, np.float32), source=source)


@pytest.mark.parametrize(
    ("image", "match"),
    [
        (np.zeros((0, 5), np.uint8), "empty"),
        (np.zeros((10, 2), np.uint8), r"at least 3x3 pixels \(one patch\), got 2x10"),
        (np.zeros((8, 8, 2), np.uint8), r"expected shape \(H, W\), \(H, W, 3\) or \(H, W, 4\)"),
        (np.zeros((8, 8), np.int32), "dtype uint8, uint16 or float"),
        (np.full((8, 8), 200.0), r"float images must lie in \[0, 1\]"),
        ([[1, 2, 3]], "expected a numpy array"),
    ],
)
def test_bad_images(image, match):
    with pytest.raises(PlissInputError, match=match):
        centrist3_histogram(image)


def test_an_rgba_frame_is_read_as_its_rgb():
    rgba = np.random.default_rng(1).integers(0, 256, (12, 14, 4), dtype=np.uint8)
    np.testing.assert_array_equal(centrist3_histogram(rgba), centrist3_histogram(rgba[..., :3]))


def test_nan_is_located():
    image = np.zeros((8, 9, 3))
    image[2, 5, 1] = np.nan
    with pytest.raises(PlissInputError, match=r"finite values, got nan at index \(2, 5, 1\)"):
        texton_histogram(image, codebook("texton", 17))


def test_extractor_codebook_rules():
    with pytest.raises(PlissInputError, match="needs a codebook"):
        FeatureExtractor("sift")
    with pytest.raises(PlissInputError, match="takes no codebook"):
        FeatureExtractor("centrist3", codebook=codebook("centrist3", 8))
    with pytest.raises(PlissInputError, match=r"cb.npz: .*'sift' expects descriptors of width 128"):
        FeatureExtractor("sift", codebook=codebook("texton", 17, source="cb.npz"))
    with pytest.raises(PlissInputError, match="kind: expected one of 'sift'"):
        FeatureExtractor("hog")
    with pytest.raises(PlissInputError, match="max_side"):
        FeatureExtractor("sift", codebook=codebook("sift", 128), max_side=8)


def test_unreadable_and_missing_files(tmp_path):
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"\x89PNG not really")
    with pytest.raises(PlissInputError, match=r"broken\.png: cannot read as an image"):
        read_image(broken)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(PlissInputError, match="empty: no image files"):
        ImageSource(empty)
    with pytest.raises(PlissInputError, match="nothing is there"):
        ImageSource(tmp_path / "absent")
    folder = tmp_path / "frames"
    folder.mkdir()
    (folder / "000.png").write_bytes(b"")
    with pytest.raises(PlissInputError, match=r"000\.png: cannot read"):
        extract_histograms(folder, FeatureExtractor("centrist3"), progress=False)


def test_small_image_in_a_folder_names_the_file(tmp_path):
    import cv2

    cv2.imwrite(str(tmp_path / "tiny.png"), np.zeros((10, 40, 3), np.uint8))
    extractor = FeatureExtractor("sift", codebook=codebook("sift", 128))
    with pytest.raises(PlissInputError, match=r"tiny.png: image: expected at least 16x16"):
        extract_histograms(tmp_path, extractor, progress=False)


def test_cli_exit_status_2_and_no_output(tmp_path, capsys):
    import cv2

    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((40, 40, 3), np.uint8))
    wrong = tmp_path / "wrong.npz"
    save_codebook(wrong, codebook("texton", 17))
    out = tmp_path / "out" / "h.npz"
    status = main(["features", str(tmp_path), "--kind", "sift", "--codebook", str(wrong),
                   "--out", str(out), "--quiet"])
    assert status == 2 and not out.exists()
    assert "wrong.npz" in capsys.readouterr().err
    status = main(["codebook", str(tmp_path), "--kind", "sift", "--out", str(out), "--quiet"])
    assert status == 2 and "at least 256 descriptors" in capsys.readouterr().err


def test_sequence_without_frames_and_bad_levels(tmp_path, capsys):
    from pliss.io.sequence import SequenceWriter

    with SequenceWriter(tmp_path / "seq", n_frames=2, frame_rate=1.0) as writer:
        writer.write_labels(np.array([0, 1]), ["a", "b"])
    status = main(["features", str(tmp_path / "seq"), "--kind", "centrist3", "--out",
                   str(tmp_path / "h.npz"), "--quiet"])
    assert status == 2 and "needs frames" in capsys.readouterr().err
    with pytest.raises(PlissInputError,
                       match=r"levels \(--levels\): expected 0 <= levels <= 5, got 9"):
        FeatureExtractor("centrist3", levels=9)


def test_resizing_below_one_patch_is_refused():
    extractor = FeatureExtractor("sift", codebook=codebook("sift", 128), max_side=100)
    with pytest.raises(PlissInputError, match=r"frame7: image: 20x1000 shrunk .* raise max_side"):
        extractor.histogram(np.zeros((1000, 20), np.uint8), source="frame7")


def test_codebook_learning_names_a_too_small_image(tmp_path):
    import cv2

    from pliss.features.extract import learn_codebook_from_images

    cv2.imwrite(str(tmp_path / "small.png"), np.zeros((12, 40, 3), np.uint8))
    with pytest.raises(PlissInputError, match=r"small\.png: expected at least 16x16"):
        learn_codebook_from_images([tmp_path], "sift", n_words=2, progress=False)
