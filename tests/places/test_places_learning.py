"""Online learning of discovered places from their revisits."""

import numpy as np
import pytest

from pliss.eval import hungarian_matching
from pliss.places import PlaceLabeler, bootstrap, learn_prior, make_place_stream, stream_view_ratio
from pliss.places import labeler as labeler_module
from pliss.places.bootstrap import REFIT_BUDGET, refit_plan
from pliss.places.learning import RECALIBRATION_GROWTH, PlaceNull, SegmentTrail, fit_place
from pliss.places.novelty import Calibration


def test_trail_gives_the_statistics_at_the_segment_end_and_the_label_output_there():
    trail = SegmentTrail(length=3)
    trail.restart(10, 12, "row12", "a")  # the label output at frame 11
    trail.append(13, "row13", "b")
    trail.append(14, "row14", "c")
    assert trail.start == 10
    assert trail.at_end(12) == ("row12", "b")
    assert trail.at_end(13) == ("row13", "c")
    assert trail.at_end(20) == ("row14", "c")
    assert trail.at_end(5) == ("row12", "a")  # older than the trail: its oldest entry
    trail.append(15, "row15", "d")  # the trail keeps its last three frames
    assert trail.at_end(12) == ("row13", "b")


def test_a_learnt_null_keeps_its_calibration_until_the_frames_grow():
    calibration = Calibration(np.array([6, 8]), np.array([10.0, 12.0]), 0.01, 100.0)

    class Frames:
        def __init__(self, n_docs, empty=0):
            self.n_docs, self.totals = n_docs + empty, {0: empty} if empty else {}

    null = PlaceNull(calibration, training_frames=20, training_visits=1, calibrated_frames=20)
    kept = null.learnt(Frames(int(20 * RECALIBRATION_GROWTH) - 1), prior_strength=2.0)
    assert kept.calibration is calibration and kept.calibrated_frames == 20
    assert (kept.training_frames, kept.training_visits, kept.prior_strength) == (29, 2, 2.0)
    grown = kept.learnt(Frames(30), prior_strength=None)
    assert grown.calibration is None and grown.calibrated_frames is None
    assert (grown.training_frames, grown.training_visits) == (30, 3)
    # Empty frames (no features) are no training frames: 29 frames and 20 empty ones keep
    # the calibration as 29 frames do, and the null re-fits 29.
    gapped = null.learnt(Frames(29, empty=20), prior_strength=2.0)
    assert gapped.calibration is calibration and gapped.training_frames == 29


@pytest.fixture(scope="module")
def turning_stream():
    """Four places whose camera turns to a new view every 40 frames: a place found on its
    first views meets others on its revisits."""
    return make_place_stream(n_known=4, n_unseen=0, dim=256, frame_total=400, n_visits=14,
                             dwell=(50, 110), precision=200.0, view_concentration=500.0,
                             view_frames=40, rng=1)


def labeled(stream, learn, prior_strength=50.0):
    # A segment prior of 50 frames, weak enough that the camera's turns split visits (the
    # unsupervised default of 100 splits fewer of them: then learning matters less).
    h = stream.histograms
    labeler = PlaceLabeler(alpha0=learn_prior(h[::3]),
                           view_ratio=stream_view_ratio(h, max_total=None), n_particles=50,
                           calibration_replicates=60, learn_revisits=learn,
                           prior_strength=prior_strength, test_prior_strength=prior_strength,
                           rng=0)
    predicted = np.array([labeler.update(x).label for x in h])
    return labeler, predicted


def test_places_learning_their_revisits_recognise_their_other_views(turning_stream,
                                                                     monkeypatch):
    stream = turning_stream
    frozen, without = labeled(stream, learn=False)
    calibrations, draws = [], []  # (training frames, re-fits drawn) of each calibration
    fresh, calibrate = bootstrap.training_draws, labeler_module.calibrate
    monkeypatch.setattr(bootstrap, "training_draws", lambda *a: draws.append(1) or fresh(*a))
    monkeypatch.setattr(labeler_module, "calibrate", lambda *a, **k: (
        draws.clear(), calibrate(*a, **k), calibrations.append((k["training_frames"],
                                                                len(draws))))[1])
    learning, with_learning = labeled(stream, learn=True)
    # A place's calibrations re-fit it 40 times, fewer once it has learnt 256 frames: a
    # calibration's stall grows a tenth as fast with its frames.
    learnt = [(frames, n) for frames, n in calibrations if frames]
    assert all(n == refit_plan(frames, 40, REFIT_BUDGET) for frames, n in learnt)
    assert max(frames for frames, _ in learnt) > 256 and min(n for _, n in learnt) < 40
    assert learning.learn_revisits and not frozen.learn_revisits
    accuracy = hungarian_matching(stream.labels, with_learning).accuracy
    assert accuracy >= hungarian_matching(stream.labels, without).accuracy + 0.1
    assert accuracy >= 0.9 and len(set(with_learning)) < len(set(without))
    nulls = learning._nulls
    assert max(null.training_visits for null in nulls) >= 3
    # Every frame is learnt once at most, each visit from a segment of min_segment frames.
    assert sum(null.statistics.n_docs for null in nulls) <= len(stream.histograms)
    for label, null in enumerate(nulls):
        assert null.training_frames == null.statistics.n_docs
        assert null.statistics.n_docs >= null.training_visits * learning.min_segment
        # The model is the place's fit to all its frames.
        alpha, _ = fit_place(learning.segments, null.statistics, learning.segments.alpha0,
                             learning.new_place_prior_strength)
        np.testing.assert_allclose(learning.model.label_alphas[label], alpha, rtol=2e-3)
        if null.calibration is not None:  # calibrated since the frames last grew by half
            assert null.training_frames < RECALIBRATION_GROWTH * null.calibrated_frames


def test_trained_places_keep_their_models(world):
    stream, places, _ = world
    assert not PlaceLabeler(places=places, rng=0).learn_revisits
    labeler = PlaceLabeler(places=places, n_particles=30, calibration_replicates=30,
                           learn_revisits=True, rng=0)
    for h in stream.histograms[:500]:
        labeler.update(h)
    np.testing.assert_array_equal(labeler.model.label_alphas[:places.n_labels], places.alphas)
