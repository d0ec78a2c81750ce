"""A finished run read by segments: which recorded frame labels each segment."""

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.eval.changepoints import match_changepoints
from pliss.places import PlaceLabeler, fit_place_models, make_place_stream, training_set
from pliss.places.novelty import calibrate_places
from pliss.places.segments import segment_rows


def test_each_segment_takes_its_latest_frame_that_started_where_it_starts():
    # Online the change at 3 was seen at once, the one at 6 two frames late (frames 6-7 still
    # extended the segment that began at 3).
    run_lengths = [0, 1, 2, 0, 1, 2, 3, 4, 2, 3]
    rows = segment_rows(run_lengths, [3, 6])
    assert rows.tolist() == [2, 2, 2, 5, 5, 5, 9, 9, 9, 9]


def test_without_change_points_the_whole_run_is_one_segment():
    assert segment_rows([0, 1, 2, 3], []).tolist() == [3, 3, 3, 3]
    assert segment_rows([0], []).tolist() == [0]


def test_a_segment_no_online_frame_started_at_takes_the_nearest_start():
    # The segmentation puts a change at 4; online the segment was seen from 5 (and frame 7
    # briefly went back to the one from 0): the latest frame starting at 5 is read.
    run_lengths = [0, 1, 2, 3, 4, 0, 1, 7, 3]
    rows = segment_rows(run_lengths, [4])
    assert rows.tolist() == [3, 3, 3, 3, 8, 8, 8, 8, 8]


@pytest.mark.parametrize(
    ("run_lengths", "changepoints", "message"),
    [
        ([0, 1, -1], [], "map_run_length: frame 2 holds -1"),
        ([0, 2, 1], [], "map_run_length: frame 1 holds 2"),
        ([0, 1, 2], [0], "changepoints: expected strictly increasing frames in (0, 3)"),
        ([0, 1, 2], [2, 1], "changepoints: expected strictly increasing"),
        ([0, 1, 2], [3], "changepoints: expected strictly increasing"),
        ([0, 1.5, 2], [], "map_run_length"),
    ],
)
def test_bad_input_names_the_argument(run_lengths, changepoints, message):
    with pytest.raises(PlissInputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        segment_rows(run_lengths, changepoints)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reading_by_segments_labels_the_first_frames_of_a_visit(seed):
    """Weak frames (40 counts over 64 words): online, a visit's first frames carry the
    previous place's label until the filter sees the change; read by the MAP segmentation
    they get their own. Measured: online 90.3 / 91.2 / 93.1 %, by segments 100 / 100 /
    94.0 % (seed 2: two changes missed by the segmentation, whose merged visits take one
    label)."""
    stream = make_place_stream(n_known=4, n_unseen=0, dim=64, frame_total=40, n_visits=14,
                               dwell=(20, 40), precision=50.0, rng=seed)
    histograms, labels = training_set(stream, per_place=60, rng=4)
    places = calibrate_places(fit_place_models(histograms, labels, rng=5), replicates=100,
                              rng=6)
    labeler = PlaceLabeler(places=places, n_particles=50, rng=7)
    results = [labeler.update(h) for h in stream.histograms]
    online = np.array([r.label for r in results])
    changepoints = labeler.changepoints()
    rows = segment_rows([r.map_run_length for r in results], changepoints)
    by_segments = online[rows]
    # Every frame is read from a frame of its own segment.
    segment_of = np.searchsorted(changepoints, np.arange(len(rows)), side="right")
    assert np.array_equal(segment_of[rows], segment_of)
    truth = stream.labels
    assert np.mean(online == truth) <= 0.94
    assert np.mean(by_segments == truth) >= np.mean(online == truth) + 0.005
    found = match_changepoints(stream.changepoints, changepoints, margin=5)
    if found.false_negative == 0 and found.false_positive == 0:
        assert np.mean(by_segments == truth) == 1.0
