"""Change-point metrics: hand-derived cases and the real annotated series."""

import json

import numpy as np
import pytest

from pliss.changepoint import GaussianModel, segment
from pliss.errors import PlissInputError
from pliss.eval import covering, detection_delays, f1_score, match_changepoints


def test_f1_by_hand():
    annotations = {"a": [10, 20], "b": [11]}
    # union {0,10,11,20}; X {0,10,30}: P = 2/3; recall a = 2/3, b = 1; F1 = 20/27
    assert f1_score(annotations, [10, 30], margin=5) == pytest.approx(20 / 27)
    assert f1_score([[10, 20]], [10, 20]) == pytest.approx(1.0)
    assert f1_score([[10, 20]], []) == pytest.approx(2 * 1 * (1 / 3) / (1 + 1 / 3))


def test_one_prediction_matches_one_annotation_only():
    # Two annotated points 2 apart and one prediction between them: only one is matched.
    assert f1_score([[50, 52]], [51], margin=5) == pytest.approx(2 * 1 * (2 / 3) / (1 + 2 / 3))


def test_covering_by_hand():
    assert covering([[10]], [5], 20) == pytest.approx((5 + 10 * 2 / 3) / 20)
    assert covering([[10]], [10], 20) == pytest.approx(1.0)
    assert covering({"a": [10], "b": []}, [10], 20) == pytest.approx((1.0 + 0.5) / 2)


def test_match_and_delays():
    match = match_changepoints([100, 200, 300], [105, 230, 300, 400], margin=20)
    assert (match.correct, match.false_positive, match.false_negative) == (2, 2, 1)
    assert match.percent == pytest.approx(200 / 3)
    # MAP run length that notices the change at 10 three samples late.
    run_length = np.r_[np.arange(13), np.arange(3, 10)]
    np.testing.assert_array_equal(detection_delays([10], run_length, margin=0), [3.0])


def test_one_to_one_matching_is_maximal():
    """Nearest first, truth 30 took detection 45 and left 50 nothing within 20: 1 / 1 / 1
    where 2 / 0 / 0 is possible. Every draw matches as many as brute force finds."""
    import itertools

    match = match_changepoints([30, 50], [10, 45], margin=20)
    assert (match.correct, match.false_positive, match.false_negative) == (2, 0, 0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        truth = sorted(set(rng.integers(1, 120, rng.integers(1, 6)).tolist()))
        found = sorted(set(rng.integers(1, 120, rng.integers(0, 6)).tolist()))
        best = 0
        for k in range(min(len(truth), len(found)), 0, -1):
            if any(all(abs(t - d) <= 15 for t, d in zip(ts, ds, strict=True))
                   for ts in itertools.combinations(truth, k)
                   for ds in itertools.permutations(found, k)):
                best = k
                break
        assert match_changepoints(truth, found, margin=15).correct == best, (truth, found)
    # No true change point: the share found is undefined, not 100 %.
    assert np.isnan(match_changepoints([], [10, 20]).percent)


def test_match_as_the_paper_words_it():
    # A doorway: two changes 4 frames apart, one detection between them, a second detection
    # 10 frames after the passage and a stray one 50 frames away.
    truth, detected = [100, 104], [102, 114, 160]
    strict = match_changepoints(truth, detected, margin=20)
    assert (strict.correct, strict.false_positive, strict.false_negative) == (2, 1, 0)
    paper = match_changepoints(truth, detected, margin=20, one_to_one=False)
    assert (paper.correct, paper.false_positive, paper.false_negative) == (2, 1, 0)
    # Only the detection between them: one-to-one finds one change, the paper's count both.
    strict = match_changepoints(truth, [102], margin=20)
    paper = match_changepoints(truth, [102], margin=20, one_to_one=False)
    assert (strict.correct, strict.false_negative) == (1, 1)
    assert (paper.correct, paper.false_positive, paper.false_negative) == (2, 0, 0)
    # Several detections near one change are not false positives there; far ones are.
    paper = match_changepoints([100], [90, 95, 100, 121], margin=20, one_to_one=False)
    assert (paper.correct, paper.false_positive, paper.false_negative) == (1, 1, 0)
    assert match_changepoints([100], [], one_to_one=False).false_negative == 1


@pytest.mark.parametrize("name", ["businv", "brent_spot", "jfk_passengers", "us_population"])
def test_real_series_scores(shared_data, name):
    """The metrics on real series and their human annotations, by their definitions, and the
    detector with the benchmark's default BOCPD settings (standardised series, lambda 100)."""
    from pliss.changepoint.hazard import ConstantHazard

    series = json.loads((shared_data / "timeseries" / f"{name}.json").read_text())
    annotations = json.loads((shared_data / "timeseries" / "annotations.json").read_text())[name]
    annotators = [sorted(set(a) | {0}) for a in annotations.values()]
    raw = np.array(series["series"][0]["raw"], dtype=float)
    n = len(raw)
    # Every annotated point predicted: precision 1, every annotator's recall 1.
    union = sorted(set().union(*map(set, annotators)))
    assert f1_score(annotations, union) == pytest.approx(1.0)
    # Nothing predicted but the start (which every partition has): precision 1, recall the
    # mean of 1 / |annotator's points|.
    recall = np.mean([1.0 / len(a) for a in annotators])
    assert f1_score(annotations, []) == pytest.approx(2 * recall / (1 + recall))
    # One segment covers each annotated segment A by |A| / n, weighted by |A| / n.
    lengths = [np.diff([*a, n]) for a in annotators]
    assert covering(annotations, [], n) == pytest.approx(
        np.mean([np.sum(k.astype(float) ** 2) / n**2 for k in lengths]))
    first = {"one": annotators[0]}
    assert covering(first, annotators[0], n) == pytest.approx(1.0)

    data = (raw - raw.mean()) / raw.std()
    found = segment(data, GaussianModel(), hazard=ConstantHazard(100.0), method="exact")
    assert 1 <= len(found.changepoints) <= n // 40
    if name == "brent_spot":  # oil prices' regimes: the detector beats predicting none
        assert f1_score(annotations, found.changepoints) >= f1_score(annotations, []) + 0.15
        assert covering(annotations, found.changepoints, n) >= (
            covering(annotations, [], n) + 0.2)


def test_an_empty_annotation_is_one_annotator_without_change_points():
    # Index 0 counts in every set: the prediction at 3 is one false positive of two.
    assert f1_score([], [3]) == f1_score([[]], [3]) == f1_score(np.array([], int), [3])
    assert f1_score([], [3]) == pytest.approx(2 * 0.5 * 1.0 / 1.5)
    with pytest.raises(PlissInputError, match="annotations: expected at least one annotator"):
        f1_score({}, [3])


@pytest.mark.parametrize("call, message", [
    (lambda: covering([[]], [], 0), "n: expected"),
    (lambda: covering([[]], [], -1), "n: expected"),
    (lambda: f1_score([10, 20], [10, 20], margin=-1), "margin: expected"),
    (lambda: match_changepoints([10], [10], margin=-1), "margin: expected"),
    (lambda: detection_delays([10], np.zeros(20, int), margin=1.5), "margin: expected an integer"),
])
def test_a_series_length_or_margin_that_is_none_is_refused(call, message):
    with pytest.raises(PlissInputError, match=message):
        call()
