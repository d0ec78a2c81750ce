import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.features.codebook import (
    Codebook,
    check_codebook,
    learn_codebook,
    load_codebook,
    save_codebook,
)


def blobs(seed, n=3000, width=6, centres=12):
    rng = np.random.default_rng(seed)
    means = rng.normal(scale=10, size=(centres, width))
    return (means[rng.integers(0, centres, n)] + rng.normal(size=(n, width))).astype(np.float32)


def test_same_seed_same_codebook_other_seed_other_codebook():
    data = blobs(0)
    a = learn_codebook(data, kind="sift", n_words=20, rng=7)
    b = learn_codebook(data, kind="sift", n_words=20, rng=7)
    c = learn_codebook(data, kind="sift", n_words=20, rng=8)
    np.testing.assert_array_equal(a.centres, b.centres)
    assert not np.array_equal(a.centres, c.centres)
    assert a.n_words == 20 and a.width == 6 and a.centres.dtype == np.float32


def test_kmeans_finds_well_separated_clusters():
    rng = np.random.default_rng(1)
    means = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 20.0], [20.0, 20.0]])
    data = means[rng.integers(0, 4, 2000)] + rng.normal(scale=0.5, size=(2000, 2))
    codebook = learn_codebook(data, kind="x", n_words=4, rng=0)
    found = codebook.centres[np.argsort(codebook.centres @ [1.0, 100.0])]
    np.testing.assert_allclose(found, means, atol=0.2)


@pytest.mark.parametrize("standardise", [False, True])
def test_assignment_is_the_nearest_centre(standardise):
    data = blobs(2) * np.array([1, 10, 100, 1, 0.1, 5], np.float32)
    codebook = learn_codebook(data, kind="texton", n_words=30, standardise=standardise, rng=0)
    queries = blobs(3, n=5000) * np.array([1, 10, 100, 1, 0.1, 5], np.float32)
    words = codebook.assign(queries)
    z = (queries.astype(np.float64) - codebook.mean) / codebook.scale
    distances = ((z[:, None, :] - codebook.centres[None].astype(np.float64)) ** 2).sum(axis=-1)
    best = distances.min(axis=1)
    chosen = distances[np.arange(len(z)), words]
    np.testing.assert_allclose(chosen, best, rtol=1e-4, atol=1e-4)  # float32 products
    assert (words == distances.argmin(axis=1)).mean() > 0.999
    if standardise:
        np.testing.assert_allclose(codebook.mean, data.mean(axis=0), rtol=1e-4, atol=1e-4)
        np.testing.assert_allclose(codebook.scale, data.std(axis=0), rtol=1e-3)


def test_save_load_round_trip(tmp_path):
    codebook = learn_codebook(blobs(4), kind="texton", n_words=10, standardise=True, rng=0)
    path = tmp_path / "cb.npz"
    save_codebook(path, codebook)
    loaded = load_codebook(path)
    assert loaded.kind == "texton" and loaded.source == str(path)
    for field in ("centres", "mean", "scale"):
        np.testing.assert_array_equal(getattr(loaded, field), getattr(codebook, field))
    with np.load(path, allow_pickle=False) as data:  # nothing pickled
        assert str(data["format"]) == "pliss-codebook"
    assert list(tmp_path.iterdir()) == [path]  # no temporary left behind


def test_bad_codebooks_are_refused(tmp_path):
    with pytest.raises(PlissInputError, match=r"missing\.npz: no such file"):
        load_codebook(tmp_path / "missing.npz")
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip")
    with pytest.raises(PlissInputError, match=r"garbage\.npz: .*not a \.npz archive"):
        load_codebook(garbage)
    nan = tmp_path / "nan.npz"
    np.savez(nan, format="pliss-codebook", version=1, kind="sift",
             centres=np.full((4, 128), np.nan, np.float32), mean=np.zeros(128), scale=np.ones(128))
    with pytest.raises(PlissInputError, match=r"nan.npz: centres: expected finite"):
        load_codebook(nan)
    short = tmp_path / "short.npz"
    np.savez(short, format="pliss-codebook", version=1, kind="sift",
             centres=np.zeros((4, 128), np.float32), mean=np.zeros(12), scale=np.ones(128))
    with pytest.raises(PlissInputError, match=r"'mean': expected shape \(128,\)"):
        load_codebook(short)
    flat = tmp_path / "flat.npz"
    np.savez(flat, format="pliss-codebook", version=1, kind="sift",
             centres=np.zeros((4, 128), np.float32), mean=np.zeros(128),
             scale=np.r_[np.ones(5), 0.0, np.ones(122)])
    with pytest.raises(PlissInputError, match=r"flat\.npz: field 'scale': expected positive "
                                              r"values, got 0.0 at 5"):
        load_codebook(flat)
    other = tmp_path / "other.npz"
    np.savez(other, histograms=np.zeros((3, 4)))
    with pytest.raises(PlissInputError, match=r"expected arrays \['format', 'version'"):
        load_codebook(other)


def test_wrong_width_names_the_file():
    codebook = Codebook("centrist5", np.zeros((4, 24), np.float32), np.zeros(24, np.float32),
                        np.ones(24, np.float32), source="words.npz")
    with pytest.raises(PlissInputError, match=r"words.npz: .*width 128.*width 24"):
        check_codebook(codebook, kind="sift", width=128)
    with pytest.raises(PlissInputError, match=r"descriptors: expected shape \(N, 24\)"):
        codebook.assign(np.zeros((3, 17)))


def test_too_few_descriptors():
    with pytest.raises(PlissInputError, match="at least 256 descriptors"):
        learn_codebook(np.zeros((100, 3)), kind="sift")


def test_flat_descriptors_are_refused_not_clustered_into_one_word():
    flat = np.zeros((500, 128), np.float32)
    flat[:3, 0] = [1.0, 2.0, 3.0]  # four distinct descriptors among 500
    with pytest.raises(PlissInputError, match=r"descriptors: only 4 distinct among 500 \(flat "
                                              r"or repeated images\?\); k-means into 8 words"):
        learn_codebook(flat, kind="sift", n_words=8, rng=0)


def test_codebook_max_side_is_checked_before_any_image(tmp_path):
    import cv2

    from pliss.features.extract import learn_codebook_from_images

    cv2.imwrite(str(tmp_path / "a.png"), np.full((120, 160, 3), 128, np.uint8))
    with pytest.raises(PlissInputError, match=r"max_side \(--max-side\): expected at least "
                                              r"\d+ \(one sift patch\), got 8"):
        learn_codebook_from_images([tmp_path], "sift", n_words=8, max_side=8, progress=False)
