"""The novelty test's own segment estimator (pliss.places.segment_test)."""

import numpy as np
import pytest

from pliss.changepoint import DCMModel
from pliss.places import PlaceLabeler
from pliss.places.novelty import statistic
from pliss.places.segment_test import SegmentTest, segment_strengths


def _frames(rng, alpha, n, total=300):
    return np.array([rng.multinomial(total, rng.dirichlet(alpha)) for _ in range(n)])


@pytest.fixture
def two_places():
    rng = np.random.default_rng(0)
    base = rng.dirichlet(np.ones(64)) * 64
    other = base.copy()
    other[:16] = other[:16][::-1] * 3.0  # a place whose first words differ
    return rng, base * 2.0, other * 2.0, (base + other)  # and a broad prior over both


def test_the_filters_estimator_is_not_recomputed(two_places):
    rng, place, other, alpha0 = two_places
    segments = DCMModel(alpha0=alpha0, prior_strength=50.0)
    test = SegmentTest(segments, 50.0)
    assert test.own and test.model is segments
    state = segments.prior_state()
    for x in _frames(rng, place, 10):
        state = segments.update(state, x)
    # The frames it is shown are another place's: scored from the filter's own state, the
    # statistic is the state's, whatever frames were kept, and nothing is updated again.
    for x in _frames(rng, other, 10):
        test.append(x)
    calls = []
    update = segments.update
    segments.update = lambda *args: calls.append(1) or update(*args)
    got = test.of_segment(state, 0, 10, place[None, :])
    segments.update = update
    assert not calls
    np.testing.assert_array_equal(got, statistic(segments, state, 0, place[None, :]))
    assert not np.allclose(got, test.of_frames(list(test._frames), place[None, :]))
    assert np.isfinite(test.of_segment(state, 0, 500, place[None, :])).all()  # no length cap


def test_its_own_estimator_scores_the_last_frames(two_places):
    rng, place, other, alpha0 = two_places
    segments = DCMModel(alpha0=alpha0, prior_strength=100.0)
    test = SegmentTest(segments, 5.0, max_length=12)
    assert not test.own and test.model.prior_strength == 5.0
    frames = np.vstack([_frames(rng, place, 20), _frames(rng, other, 8)])
    for x in frames:
        test.append(x)
    alphas = np.vstack([place, other])
    # The last 8 frames (those of `other`) through a fresh estimator of 5 frames' prior.
    weak = DCMModel(alpha0=alpha0, prior_strength=5.0)
    state = weak.prior_state()
    for x in frames[-8:]:
        state = weak.update(state, x)
    expected = statistic(weak, state, 0, alphas)
    np.testing.assert_allclose(test.of_segment(None, 0, 8, alphas), expected, rtol=1e-12)
    np.testing.assert_allclose(test.of_frames(frames[-8:], alphas), expected, rtol=1e-12)
    with pytest.raises(ValueError, match="at most 12 frames kept, got 16"):
        test.of_segment(None, 0, 16, alphas)
    # A weaker prior's estimate fits the segment closer than the filter's of 100 frames'
    # prior: every statistic is higher by the same amount (the places' terms are the same).
    strong = DCMModel(alpha0=alpha0, prior_strength=100.0)
    state = strong.prior_state()
    for x in frames[-8:]:
        state = strong.update(state, x)
    filters = statistic(strong, state, 0, alphas)
    gain = expected - filters
    assert gain[0] > 50.0 and gain[0] == pytest.approx(gain[1])


def test_the_defaults_with_and_without_trained_places():
    assert segment_strengths(False) == (50.0, 50.0)
    assert segment_strengths(False, 80.0) == (80.0, 80.0)  # the filter's own estimate
    assert segment_strengths(True) == (100.0, 20.0)
    assert segment_strengths(True, 50.0) == (50.0, 20.0)
    assert segment_strengths(True, None, 100.0) == (100.0, 100.0)
    with pytest.raises(Exception, match="prior_strength"):
        segment_strengths(True, 0.0)


def test_a_bad_strength_is_refused():
    with pytest.raises(Exception, match="test_prior_strength"):
        SegmentTest(DCMModel(alpha0=np.ones(4)), -1.0)


def test_the_labeler_calibrates_for_the_tests_estimator(world, monkeypatch):
    stream, places, _ = world
    histograms = stream.histograms[:200]
    default = [r.to_record() for r in _run(PlaceLabeler(places=places, n_particles=30, rng=5),
                                           histograms)]
    same = [r.to_record() for r in _run(PlaceLabeler(places=places, n_particles=30, rng=5,
                                                     test_prior_strength=50.0), histograms)]
    assert same == default  # the filter's own estimator: the same run
    import pliss.places.labeler as labeler_module

    calibrated_for, calibrate = [], labeler_module.calibrate

    def recording(alpha, model, **kwargs):
        calibrated_for.append(model.prior_strength)
        return calibrate(alpha, model, **kwargs)

    monkeypatch.setattr(labeler_module, "calibrate", recording)
    labeler = PlaceLabeler(places=places, n_particles=30, rng=5, test_prior_strength=10.0,
                           calibration_replicates=50)
    # The stored thresholds hold for the filter's estimator (50 frames), not this one.
    assert all(c is None for c in labeler._calibrations)
    results = _run(labeler, histograms)
    assert labeler.test.model.prior_strength == 10.0
    assert any(c is not None for c in labeler._calibrations)
    assert calibrated_for and set(calibrated_for) == {10.0}  # for the test's estimator
    truth = stream.labels[:200]
    trained = np.isin(truth, places.names)
    labels = np.array([r.label for r in results])
    assert trained.sum() > 100 and np.mean(labels[trained] == truth[trained]) >= 0.8

def test_blank_frames_are_part_of_the_tested_segment(world):
    # The filter counts a blank frame in its segment; re-estimated, the test's segment must
    # hold it too: with the filter's own strength, recomputing gives the filter's statistic.
    stream, places, _ = world
    histograms = stream.histograms[:60].copy()
    histograms[20:24] = 0
    labeler = PlaceLabeler(places=places, n_particles=30, rng=2)
    recomputing = SegmentTest(labeler.segments, 25.0)
    recomputing.model = labeler.segments.with_prior_strength(labeler.segments.prior_strength)
    compared = []
    for t, x in enumerate(histograms):
        labeler.update(x)
        recomputing.append(x)  # the labeler thins nothing here: 400 counts a frame
        best = labeler.filter.map_index
        length = int(labeler.filter.run_lengths[best]) + 1
        if length <= 32:
            np.testing.assert_allclose(
                recomputing.of_segment(labeler.filter.states, best, length, places.alphas),
                statistic(labeler.segments, labeler.filter.states, best, places.alphas),
                rtol=1e-9, atol=1e-6)
            compared.append((t - length + 1, t))
    assert any(first <= 20 and last >= 23 for first, last in compared)  # over the blanks


def test_the_held_out_level_holds_for_its_estimator_only(world):
    from dataclasses import replace

    places = world[1]

    measured = replace(places, heldout_quantiles=np.zeros(len(places.threshold_lengths)))
    with pytest.raises(Exception, match="test_prior_strength: the models' held-out level was "
                                        "measured for a test estimate of 50 frames' prior, got 20"):
        PlaceLabeler(places=measured, heldout_null=True, test_prior_strength=20.0)


def _run(labeler, histograms):
    return [labeler.update(h) for h in histograms]
