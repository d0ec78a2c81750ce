"""The shared .npz reader: every damaged or foreign file is one error naming it."""

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.npz import load_npz, save_npz


def test_round_trip_reads_every_array(tmp_path):
    path = tmp_path / "arrays.npz"
    save_npz(path, counts=np.arange(6).reshape(2, 3), name=np.array("kitchen"))
    arrays = load_npz(path, ("counts",))
    assert sorted(arrays) == ["counts", "name"]
    np.testing.assert_array_equal(arrays["counts"], np.arange(6).reshape(2, 3))
    assert str(arrays["name"]) == "kitchen"
    assert [p.name for p in tmp_path.iterdir()] == ["arrays.npz"]  # no temporary left


def test_an_empty_archive_is_read_as_no_arrays(tmp_path):
    path = tmp_path / "empty.npz"
    np.savez(path)
    assert load_npz(path) == {}


@pytest.mark.parametrize("content, expected", [
    (b"", r"not a \.npz archive \(it begins b''"),
    (b"garbage text, not an archive", r"not a \.npz archive \(it begins b'garb'"),
    (b"\x93NUMPY\x01\x00", r"not a \.npz archive"),
    (b"\x89PNG\r\n\x1a\n", r"not a \.npz archive"),
])
def test_a_file_that_is_not_an_archive_is_named_as_such(tmp_path, content, expected):
    # np.load would call such a file "pickled data" and point at allow_pickle.
    path = tmp_path / "models.npz"
    path.write_bytes(content)
    message = rf"models\.npz: cannot read place models: {expected}"
    with pytest.raises(PlissInputError, match=message):
        load_npz(path, content="place models")


def test_a_truncated_archive_names_the_file(tmp_path):
    path = tmp_path / "scans.npz"
    save_npz(path, ranges=np.random.default_rng(0).random((200, 360)))
    path.write_bytes(path.read_bytes()[:300])
    with pytest.raises(PlissInputError, match=r"scans\.npz: cannot read scans \("):
        load_npz(path, content="scans")


def test_missing_file_folder_and_arrays_are_named(tmp_path):
    with pytest.raises(PlissInputError, match=r"absent\.npz: no such file \(expected a map\)"):
        load_npz(tmp_path / "absent.npz", content="a map")
    with pytest.raises(PlissInputError, match=r"expected a file of a map, found a folder"):
        load_npz(tmp_path, content="a map")
    path = tmp_path / "hist.npz"
    save_npz(path, labels=np.array(["a", "b"]))
    with pytest.raises(PlissInputError,
                       match=r"hist\.npz: cannot read .npz: expected arrays \['histograms'\], "
                             r"it has \['labels'\]"):
        load_npz(path, ("histograms", "labels"))


def test_pickled_objects_are_refused_not_run(tmp_path):
    path = tmp_path / "objects.npz"
    np.savez(path, things=np.array([{"a": 1}, None], dtype=object))
    with pytest.raises(PlissInputError, match=r"objects\.npz: cannot read .npz \(.*pickle"):
        load_npz(path)


def test_a_truncated_archive_is_closed_when_refused(tmp_path):
    # np.load left the file open when the archive was cut short (a ResourceWarning).
    import gc
    import warnings

    np.savez(tmp_path / "whole.npz", x=np.arange(1000))
    (tmp_path / "cut.npz").write_bytes((tmp_path / "whole.npz").read_bytes()[:300])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(PlissInputError, match=r"cut\.npz: cannot read \.npz"):
            load_npz(tmp_path / "cut.npz")
        gc.collect()
    assert not [w for w in caught if issubclass(w.category, ResourceWarning)]
