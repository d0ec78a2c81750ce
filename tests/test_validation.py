"""The shared argument checks: one seed reproduces a run, a bad one is named."""

import os

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.validation import as_generator


def test_a_seed_gives_the_same_stream_and_a_generator_is_kept():
    assert as_generator(7).random() == np.random.default_rng(7).random()
    generator = np.random.default_rng(1)
    assert as_generator(generator) is generator
    assert as_generator(np.int64(3)).random() == np.random.default_rng(3).random()


@pytest.mark.parametrize("seed, message", [
    (-1, r"rng: expected a seed >= 0, got -1"),  # NumPy's own: "expected non-negative integer"
    ("7", r"rng: expected an int seed or numpy\.random\.Generator, got"),
    (1.5, r"rng: expected an int seed"),
])
def test_a_bad_seed_is_named(seed, message):
    with pytest.raises(PlissInputError, match=message):
        as_generator(seed)


def test_two_spellings_of_one_file_are_the_same_path(tmp_path):
    # A case-insensitive system's other spelling is the same file on disk, as a hard link is.
    from pliss.validation import check_distinct, same_path

    (tmp_path / "a").write_text("x")
    os.link(tmp_path / "a", tmp_path / "b")
    (tmp_path / "c").write_text("x")
    assert same_path(tmp_path / "a", tmp_path / "b")
    assert same_path(tmp_path / "a", tmp_path / "sub" / ".." / "a")
    assert not same_path(tmp_path / "a", tmp_path / "c")
    assert not same_path(tmp_path / "a", tmp_path / "missing")
    with pytest.raises(PlissInputError, match="is given twice"):
        check_distinct([tmp_path / "a", tmp_path / "c", tmp_path / "b"], "SEQUENCE")
    check_distinct([tmp_path / "a", tmp_path / "c"], "SEQUENCE")
