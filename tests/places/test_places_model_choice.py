"""Segments predicted by the places' models (``model_choice``) on visits whose view changes."""

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.eval.changepoints import match_changepoints
from pliss.places import PlaceLabeler, fit_place_models, make_place_stream, training_set
from pliss.places.novelty import calibrate_places

VIEW_FRAMES = 15  # a camera turns to another wall every 15 frames


@pytest.fixture(scope="module")
def turning_world():
    """Places so alike that one frame often reads as another (90 % of their words shared),
    visited and trained in views of 15 frames each."""
    stream = make_place_stream(n_known=4, n_unseen=0, dim=256, frame_total=1200, n_visits=10,
                               dwell=(50, 110), precision=50.0, sharing=0.9,
                               view_concentration=1000.0, view_frames=VIEW_FRAMES, rng=11)
    histograms, labels = training_set(stream, per_place=80, view_concentration=1000.0,
                                      visit_frames=VIEW_FRAMES, rng=12)
    views = np.arange(len(histograms)) // VIEW_FRAMES
    places = calibrate_places(fit_place_models(histograms, labels, rng=13), replicates=100,
                              heldout=(histograms, labels, views), rng=14)
    return stream, places


def labeled(stream, places, **options):
    labeler = PlaceLabeler(places=places, n_particles=50, heldout_null=True,
                           calibration_replicates=100, rng=0, **options)
    labels = np.array([labeler.update(h).label for h in stream.histograms])
    match = match_changepoints(stream.changepoints, labeler.changepoints(), margin=20)
    return np.mean(labels == stream.labels), match


def test_model_choice_keeps_a_visit_whole_across_its_views(turning_world):
    stream, places = turning_world
    accuracy, match = labeled(stream, places)
    chosen_accuracy, chosen = labeled(stream, places, model_choice=True, likelihood_power=0.05)
    # The segment's own DCM takes each new view for a new segment, whose label starts again
    # from a frame or two; the places' models explain every view of their place.
    assert match.false_positive >= 3 * len(stream.changepoints)
    assert chosen.false_positive <= match.false_positive / 3
    assert chosen.false_negative == match.false_negative == 0
    assert chosen_accuracy >= accuracy + 0.03
    assert chosen_accuracy >= 0.84


def test_likelihood_power_is_a_power_in_zero_one_for_the_mixture(turning_world):
    _, places = turning_world
    for bad in (0.0, 1.5, -1.0):
        with pytest.raises(PlissInputError, match="likelihood_power"):
            PlaceLabeler(places=places, model_choice=True, likelihood_power=bad)
    with pytest.raises(PlissInputError, match="model_choice=True"):
        PlaceLabeler(places=places, likelihood_power=0.05)


def test_view_frames_turn_the_view_within_a_visit():
    options = dict(n_known=3, n_unseen=0, dim=32, frame_total=500, n_visits=6, dwell=(40, 40),
                   precision=20.0, view_concentration=2000.0, rng=3)
    whole = make_place_stream(**options)
    assert np.array_equal(make_place_stream(**options, view_frames=40).histograms,
                          whole.histograms)
    turning = make_place_stream(**options, view_frames=10).histograms
    proportions = turning / turning.sum(axis=1, keepdims=True)
    step = np.abs(np.diff(proportions, axis=0)).sum(axis=1)
    # Within a view consecutive frames barely differ; at every tenth frame the view changes.
    inside = np.ones(len(step), dtype=bool)
    inside[9::10] = False
    assert np.median(step[~inside]) > 3 * np.median(step[inside])
    for bad, error in (({"view_frames": 0}, "view_frames"),
                       ({"view_frames": 5, "view_concentration": None}, "view_concentration")):
        with pytest.raises(PlissInputError, match=error):
            make_place_stream(**{**options, **bad})
