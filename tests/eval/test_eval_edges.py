"""Scoring at its edges: tolerance windows closed at the margin, the nearest match, every
annotator's change points, a category's recall, trained labels kept as themselves."""

import numpy as np

from pliss.eval.changepoints import detection_delays, f1_score, match_changepoints
from pliss.eval.labels import hungarian_matching, per_category_accuracy


def test_a_detection_exactly_at_the_margin_counts():
    assert f1_score([[10]], [15], margin=5) == 1.0
    assert f1_score([[10]], [16], margin=5) < 1.0
    assert match_changepoints([100], [120], margin=20, one_to_one=False).correct == 1
    assert match_changepoints([100], [121], margin=20, one_to_one=False).correct == 0


def test_each_truth_takes_its_nearest_detection():
    # 11 is nearer 10 and 14 nearer 18: taking the farthest would leave 18 unmatched.
    assert f1_score([[10, 18]], [11, 14], margin=5) == 1.0


def test_precision_counts_a_detection_any_annotator_marked():
    assert f1_score({"a": [10], "b": [50]}, [10, 50], margin=5) == 1.0


def test_frame_zero_is_no_change_point():
    assert match_changepoints([0, 100], [100]) == match_changepoints([100], [100])
    assert match_changepoints([0, 100], [100]).false_negative == 0


def test_a_delay_is_measured_within_the_change_s_own_window():
    # The run length drops at 32: the change at 30 is found 2 frames late, the one at 10
    # never (its window ends at 10 + margin).
    run_lengths = np.r_[np.arange(32), np.arange(8)]
    delays = detection_delays([10, 30], run_lengths, margin=3)
    assert np.isnan(delays[0]) and delays[1] == 2


def test_per_category_accuracy_is_each_category_s_recall():
    assert per_category_accuracy(["a", "a", "b"], ["a", "b", "b"]) == {"a": 0.5, "b": 1.0}


def test_trained_labels_are_matched_to_themselves():
    # room-0's label lies on room-1's frames: matched freely it would take room-1, kept it
    # stays room-0 (and the found label may not take a kept room).
    truth = ["room-0"] * 3 + ["room-1"] * 3
    predicted = ["new-1"] * 3 + ["room-0"] * 3
    assert hungarian_matching(truth, predicted).mapping == {"new-1": "room-0",
                                                           "room-0": "room-1"}
    assert hungarian_matching(truth, predicted, keep=("room-0",)).mapping == {
        "room-0": "room-0"}
