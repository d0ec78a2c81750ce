"""Arguments of the places' API refused by name where they would fail later, or fit nonsense."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.places import PlaceLabeler, fit_place_models, learn_prior, unsupervised_prior

HISTOGRAMS = np.random.default_rng(0).integers(1, 5, (30, 8))
LABELS = np.array(["kitchen"] * 15 + ["hall"] * 15)


@pytest.mark.parametrize("value", [-3, 0, 2.5, "model", True])
def test_a_thinning_is_a_count_or_none(value):
    # They failed at the first frame with NumPy's errors (or blamed the histograms).
    message = r"max_total: expected a whole number of counts >= 1 a frame, or None"
    with pytest.raises(PlissInputError, match=message):
        PlaceLabeler(alpha0=np.ones(8), max_total=value)
    with pytest.raises(PlissInputError, match=message):
        fit_place_models(HISTOGRAMS, LABELS, max_total=value)


def test_other_arguments_are_named():
    with pytest.raises(PlissInputError, match="frame_total: expected a finite number > 0"):
        PlaceLabeler(alpha0=np.ones(8), frame_total=-3)
    with pytest.raises(PlissInputError, match="frame_total: expected a finite number > 0"):
        PlaceLabeler(alpha0=np.ones(8), frame_total=0)  # was taken for "not given"
    with pytest.raises(PlissInputError, match=r"labels: expected 30 labels \(one per "
                                              r"histogram, shape \(30,\)\), got shape \(30, 1\)"):
        fit_place_models(HISTOGRAMS, LABELS[:, None])
    with pytest.raises(PlissInputError, match=r"include: expected a tuple of label names, got "
                                              r"the string 'transition'"):
        fit_place_models(HISTOGRAMS, LABELS, include="transition")
    for sample in (0, 1):
        with pytest.raises(PlissInputError, match="prior_sample"):
            fit_place_models(HISTOGRAMS, LABELS, prior_sample=sample)
    # One frame fitted a point mass as the prior (entries of 1e8 beside 1e-3).
    with pytest.raises(PlissInputError, match="the prior is fitted to 2 frames or more, got 1"):
        learn_prior(HISTOGRAMS[:1])
    with pytest.raises(PlissInputError, match="the prior is fitted to 2 frames or more, got 1"):
        unsupervised_prior(HISTOGRAMS[:1])
    assert PlaceLabeler(alpha0=np.ones(8), max_total=None, frame_total=40).frame_total == 40
    assert fit_place_models(HISTOGRAMS, LABELS, max_total=None).names == ("hall", "kitchen")


@pytest.mark.parametrize("options, message", [
    (dict(dim=0), "dim: expected a finite number > 0"),
    (dict(dwell=(50, 10)), r"dwell: expected \(shortest, longest\) frames of a visit"),
    (dict(dwell=(0, 0)), "dwell: expected a finite number > 0"),
    (dict(precision=-1), "precision: expected a finite number > 0"),
    (dict(sharing=2), r"sharing: expected a probability in \[0, 1\]"),
    (dict(frame_total=-5), "frame_total: expected a finite number > 0"),
    (dict(view_concentration=0), "view_concentration: expected a finite number > 0"),
    (dict(n_unseen=-1), "n_unseen: expected a finite number >= 0"),  # it made none
])
def test_a_synthetic_stream_s_arguments_are_named(options, message):
    from pliss.places import make_place_stream

    with pytest.raises(PlissInputError, match=message):
        make_place_stream(**options)


def test_a_training_set_s_arguments_are_named():
    from pliss.places import make_place_stream, training_set

    stream = make_place_stream(dim=16, frame_total=50, rng=0)
    with pytest.raises(PlissInputError, match="per_place: expected a finite number > 0"):
        training_set(stream, per_place=0)
    with pytest.raises(PlissInputError, match="visit_frames: expected a finite number > 0"):
        training_set(stream, visit_frames=0, view_concentration=10.0)
    histograms, labels = training_set(stream, per_place=4, rng=0)
    assert histograms.shape == (20, 16) and (histograms.sum(axis=1) == 50).all()
    assert labels.tolist() == [f"place-{k}" for k in range(5) for _ in range(4)]


def test_a_run_s_results_as_one_array():
    """distribution_matrix: every label of the run a column in order of creation, 0 where a
    frame did not know it (before it was found, after it was forgotten); rows sum to 1."""
    from pliss.places.results import FrameResult, distribution_matrix

    def result(frame, names, distribution):
        return FrameResult(frame, names[int(np.argmax(distribution))], max(distribution),
                           tuple(names), np.array(distribution), np.array(distribution), 0.0,
                           frame, False)

    results = [result(0, ["kitchen"], [1.0]),
               result(1, ["kitchen", "new-1"], [0.25, 0.75]),
               result(2, ["kitchen", "new-1", "new-2"], [0.5, 0.25, 0.25]),
               result(3, ["kitchen", "new-2"], [0.4, 0.6])]  # new-1 forgotten
    distributions, names = distribution_matrix(results)
    assert names == ("kitchen", "new-1", "new-2")
    np.testing.assert_allclose(distributions, [[1.0, 0.0, 0.0], [0.25, 0.75, 0.0],
                                               [0.5, 0.25, 0.25], [0.4, 0.0, 0.6]])
    empty, none = distribution_matrix([])
    assert empty.shape == (0, 0) and none == ()


def test_whole_numbers_of_any_type_are_counts():
    from pliss.places import make_place_stream
    from pliss.places.frames import check_max_total

    assert check_max_total(100.0) == 100 and check_max_total(np.int64(7)) == 7
    stream = make_place_stream(n_known=3.0, dim=32.0, frame_total=40.0, n_visits=6.0, rng=0)
    assert stream.histograms.shape[1] == 32 and (stream.histograms.sum(axis=1) == 40).all()


def test_labels_dropped_from_python_are_a_list():
    from pliss.maps import drop_labels

    with pytest.raises(PlissInputError, match=r"expected a list of label names or patterns, "
                                              r"got the string 'new-\*'"):
        drop_labels(np.full((2, 2), 0.5), np.arange(2), ("a", "new-1"), "new-*")
