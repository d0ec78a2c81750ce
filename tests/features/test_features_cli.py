import cv2
import numpy as np
import pytest
from features_scenes import scene

from pliss.cli import main
from pliss.features import FeatureExtractor, extract_histograms, load_codebook
from pliss.features.extract import learn_codebook_from_images
from pliss.io.sequence import SequenceWriter

CATEGORIES = ["kitchen", "kitchen", "corridor", "office", "office", "office"]


@pytest.fixture(scope="module")
def sequence(tmp_path_factory):
    path = tmp_path_factory.mktemp("seq") / "run1"
    rng = np.random.default_rng(0)
    with SequenceWriter(path, n_frames=6, frame_rate=5.0, label_names=["kitchen", "corridor",
                                                                      "office"]) as writer:
        writer.write_labels(np.array([0, 0, -1, 2, 2, 2]), CATEGORIES)
        for i in range(6):
            writer.write_frame(i, scene(rng, 60, 80))
    return path


def test_codebook_and_features_commands(sequence, tmp_path, capsys):
    codebook = tmp_path / "cb.npz"
    status = main(["codebook", str(sequence), "--kind", "sift", "--words", "16", "--descriptors",
                   "300", "--seed", "3", "--out", str(codebook), "--quiet"])
    assert status == 0 and load_codebook(codebook).n_words == 16
    out = tmp_path / "hist.npz"
    status = main(["features", str(sequence), "--kind", "sift", "--codebook", str(codebook),
                   "--levels", "1", "--out", str(out), "--quiet"])
    assert status == 0
    with np.load(out, allow_pickle=False) as data:
        histograms = data["histograms"]
        assert histograms.shape == (6, 4 * 16) and histograms.dtype == np.int64
        assert (histograms.sum(axis=1) == 6 * 9).all()  # 16x16 patches of an 80x60 frame
        assert data["labels"].tolist() == CATEGORIES
        assert data["room_ids"].tolist() == [0, 0, -1, 2, 2, 2]
        assert str(data["kind"]) == "sift" and int(data["levels"]) == 1
    # the same as the library call, frame by frame
    extractor = FeatureExtractor("sift", codebook=load_codebook(codebook), levels=1)
    np.testing.assert_array_equal(extract_histograms(sequence, extractor, progress=False)
                                  .histograms, histograms)
    assert "6 histograms of 64 bins" in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "message"), [
    # Each wrote a file of another format or took a source twice.
    (["--out", "OUT/cb.png"], "cb.png: expected a file name ending .npz"),
    (["--out", ""], "--out: expected a path, got ''"),
    (["SEQ", "--out", "OUT/cb.npz"], "is given twice; give each source once"),
    (["--out", "/proc/pliss-cb.npz"], "/proc/pliss-cb.npz: cannot write a file in its folder"),
])
def test_codebook_refuses_what_it_would_misdo(sequence, tmp_path, capsys, monkeypatch, argv,
                                              message):
    import pliss.cli.codebook as command

    def never(*args, **kwargs):
        raise AssertionError("learned before its output was checked")

    monkeypatch.setattr(command, "learn_codebook_from_images", never)
    sources = [str(sequence)] * (2 if "SEQ" in argv else 1)
    argv = [a.replace("OUT", str(tmp_path)) for a in argv if a != "SEQ"]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "cb.npz")]
    assert main(["codebook", *sources, "--kind", "sift", "--quiet", *argv]) == 2
    assert message in capsys.readouterr().err
    assert not list(tmp_path.glob("cb*"))


def test_codebook_learning_is_reproducible(sequence):
    kwargs = dict(n_words=8, n_images=4, n_descriptors=2000, rng=5, progress=False)
    a = learn_codebook_from_images([sequence], "texton", **kwargs)
    b = learn_codebook_from_images([sequence], "texton", **kwargs)
    np.testing.assert_array_equal(a.centres, b.centres)
    np.testing.assert_array_equal(a.mean, b.mean)
    assert a.kind == "texton" and a.width == 17


def test_image_folder_without_labels(tmp_path):
    folder = tmp_path / "images"
    folder.mkdir()
    rng = np.random.default_rng(1)
    for name in ("b.png", "a.jpg", "c.png"):
        cv2.imwrite(str(folder / name), scene(rng, 30, 40))
    (folder / "notes.txt").write_text("not an image")
    out = tmp_path / "h.npz"
    assert main(["features", str(folder), "--kind", "centrist3", "--levels", "0", "--out",
                 str(out), "--quiet"]) == 0
    with np.load(out) as data:
        assert data["histograms"].shape == (3, 256)
        assert (data["histograms"].sum(axis=1) == 28 * 38).all()
        assert data["frames"].tolist() == ["a.jpg", "b.png", "c.png"]  # natural name order
        assert "labels" not in data.files


def test_resizing_policy_shrinks_large_images_only():
    extractor = FeatureExtractor("centrist3", levels=0, max_side=100)
    assert extractor.histogram(np.zeros((300, 400), np.uint8)).sum() == 73 * 98  # 400 -> 100
    assert extractor.histogram(np.zeros((30, 40), np.uint8)).sum() == 28 * 38  # not enlarged
    keep = FeatureExtractor("centrist3", levels=0, max_side=None)
    assert keep.histogram(np.zeros((300, 400), np.uint8)).sum() == 298 * 398


@pytest.mark.parametrize("kind", ["centrist5", "texton"])
def test_dense_kinds_count_every_pixel(sequence, kind):
    codebook = learn_codebook_from_images([sequence], kind, n_words=8, n_images=3,
                                          n_descriptors=1500, rng=0, progress=False)
    extractor = FeatureExtractor(kind, codebook=codebook, levels=2)
    table = extract_histograms(sequence, extractor, progress=False)
    border = 2 if kind == "centrist5" else 0
    assert table.histograms.shape == (6, 16 * 8) == (6, extractor.dimension)
    assert (table.histograms.sum(axis=1) == (60 - 2 * border) * (80 - 2 * border)).all()
