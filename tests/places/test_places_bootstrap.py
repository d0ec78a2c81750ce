"""The bootstrap's replicate estimator runs the labeler's own segment estimator."""

import numpy as np
import pytest

from pliss.changepoint import DCMModel
from pliss.errors import PlissInputError
from pliss.places import bootstrap
from pliss.places.bootstrap import (
    MAX_BOOTSTRAP_BYTES,
    MIN_REFITS,
    REFIT_BUDGET,
    ReplicateSegments,
    check_replicates,
    null_statistics,
    refit_plan,
    simulate_dcm,
)


def _reference(frames, model, lengths, tested):
    """The statistic's two terms as the labeler computes them: DCMModel's own state."""
    state = model.take(model.prior_state(), np.zeros(frames.shape[0], dtype=np.int64))
    own, against = [], []
    for t in range(1, max(lengths) + 1):
        state = model.update(state, frames[:, t - 1])
        if t in lengths:
            own.append(model.segment_log_likelihoods(state, state["alpha"]))
            against.append(model.segment_log_likelihoods(state, tested))
    return np.array(own).T, np.array(against).T


@pytest.mark.parametrize("refit_window, n_iter", [(16, 1), (3, 2), (None, 1)])
def test_replicates_follow_the_labelers_estimator(refit_window, n_iter):
    rng = np.random.default_rng(0)
    alpha0 = rng.gamma(0.5, 1.0, 40) + 0.05
    alpha = rng.gamma(0.4, 2.0, 40) + 0.01
    # 300 counts over 40 words: many counts beyond the estimator's dense cap of 16.
    frames = np.stack([simulate_dcm(alpha, 25, 300, rng) for _ in range(12)], axis=1)
    assert (frames >= 16).any() and (frames == 0).any()
    model = DCMModel(alpha0=alpha0, prior_strength=5.0, n_iter=n_iter,
                     refit_window=refit_window)
    tested = rng.gamma(1.0, 1.0, (25, 40)) + 0.1
    lengths = [1, 2, 5, 8, 12]
    own, against = ReplicateSegments(frames, model).log_likelihoods(lengths, tested)
    ref_own, ref_against = _reference(frames, model, lengths, tested)
    assert own.shape == (25, 5)
    np.testing.assert_allclose(own, ref_own, rtol=1e-7)
    np.testing.assert_allclose(against, ref_against, rtol=1e-7)
    # The statistic itself, a small difference of two large numbers, to a hundredth of a nat.
    np.testing.assert_allclose(own - against, ref_own - ref_against, atol=1e-2)
    assert np.ptp(own - against) > 10.0


def test_null_statistics_are_reproducible_and_count_the_refits_error():
    alpha = np.random.default_rng(3).gamma(0.5, 2.0, 60) + 0.01
    model = DCMModel(alpha0=np.full(60, alpha.mean()), prior_strength=5.0)
    first = null_statistics(alpha, model, total=200, replicates=50, training_frames=10,
                            refits=5, rng=4)
    again = null_statistics(alpha, model, total=200, replicates=50, training_frames=10,
                            refits=5, rng=4)
    np.testing.assert_array_equal(first, again)
    assert first.shape == (50, 10)
    exact = null_statistics(alpha, model, total=200, replicates=50, rng=4)
    # Against models re-fitted to 10 frames the statistic gains their error as it grows.
    gap = first.mean(axis=0) - exact.mean(axis=0)
    assert gap[-1] > 5 * exact.std(axis=0)[-1] / np.sqrt(50) and gap[-1] > gap[0]


def test_a_budget_takes_fewer_refits_of_a_large_place_only():
    assert refit_plan(3000, 40, None) == 40
    assert refit_plan(256, 40, REFIT_BUDGET) == 40  # 40 re-fits of 256 frames fit the budget
    assert refit_plan(257, 40, REFIT_BUDGET) == 39
    assert refit_plan(1000, 40, REFIT_BUDGET) == 10
    assert refit_plan(3000, 40, REFIT_BUDGET) == refit_plan(10**6, 40, REFIT_BUDGET) == MIN_REFITS
    assert refit_plan(10, 5, REFIT_BUDGET) == 5
    with pytest.raises(PlissInputError, match="refit_budget: expected"):
        refit_plan(10, 5, 0)


def test_a_budget_leaves_a_small_place_and_keeps_a_large_ones_thresholds(monkeypatch):
    alpha = np.random.default_rng(3).gamma(0.5, 2.0, 60) + 0.01
    model = DCMModel(alpha0=np.full(60, alpha.mean()), prior_strength=5.0)
    options = {"total": 200, "replicates": 400, "rng": 4}
    small = null_statistics(alpha, model, training_frames=10, refits=5, **options)
    np.testing.assert_array_equal(
        null_statistics(alpha, model, training_frames=10, refits=5, refit_budget=100, **options),
        small)
    drawn = []
    draws = bootstrap.training_draws
    monkeypatch.setattr(bootstrap, "training_draws",
                        lambda alpha, frames, *rest: drawn.append(frames) or draws(alpha, frames,
                                                                                   *rest))
    full = null_statistics(alpha, model, training_frames=400, refits=40, **options)
    assert drawn == [400] * 40
    drawn.clear()
    budget = null_statistics(alpha, model, training_frames=400, refits=40, refit_budget=1200,
                             **options)
    assert drawn == [400] * MIN_REFITS
    # The re-fits of 400 frames lie near each other: their thresholds agree within the
    # bootstrap's noise, where a place fitted to 40 frames (or re-fits of fewer frames) lies
    # 60 nats and more above them in the longest segments.
    forty = null_statistics(alpha, model, training_frames=40, refits=40, **options)
    thresholds = [np.quantile(d, 0.99, axis=0) for d in (full, budget, forty)]
    np.testing.assert_allclose(thresholds[1], thresholds[0], atol=10.0)
    assert np.all(thresholds[2][-2:] > thresholds[0][-2:] + 50.0)


def test_frames_of_unequal_totals_are_refused():
    frames = np.ones((2, 3, 4), dtype=np.int64)
    frames[1, 2, 0] = 5
    model = DCMModel(alpha0=np.ones(4))
    with pytest.raises(PlissInputError, match=r"frames: expected .* one total.* from 4 to 8"):
        ReplicateSegments(frames, model).log_likelihoods([1, 3], np.ones((2, 4)))


def test_refits_regularised_as_a_discovered_place_are_nearer_it():
    """A place found on a few frames is a regularised fit: re-fitted by maximum likelihood,
    the words those frames lack (here 6 frames of 300 counts over 200 words) sink to the
    floor and the null's statistics soar."""
    rng = np.random.default_rng(5)
    alpha0 = rng.gamma(1.0, 1.0, 200) + 0.1
    alpha = alpha0 * rng.gamma(2.0, 0.5, 200)
    model = DCMModel(alpha0=alpha0, prior_strength=5.0)
    options = {"total": 300, "replicates": 100, "training_frames": 6, "refits": 10, "rng": 1}
    ml = np.quantile(null_statistics(alpha, model, **options), 0.99, axis=0)
    regularised = np.quantile(null_statistics(alpha, model, refit_prior=(alpha0, 5.0),
                                              **options), 0.99, axis=0)
    assert np.all(regularised[4:] < 0.5 * ml[4:])


def test_a_bootstrap_too_large_for_memory_is_refused_before_drawing():
    # 1,024 words, 2,000 counts (2 bytes a count), 32 frames: 428 KiB a replicate.
    largest = MAX_BOOTSTRAP_BYTES // (1024 * (2 * 32 * 2 + 300))
    assert 9_000 < largest < 10_000
    assert check_replicates(200, 1024, 2000) == 200
    assert check_replicates(largest, 1024, 2000) == largest
    with pytest.raises(PlissInputError, match=rf"replicates \(--replicates, "
                                              rf"--calibration-replicates\): 1,000,000,000 "
                                              rf"bootstrap segments of 32 frames of 1,024 words "
                                              rf"need about .* GiB; expected at most {largest:,}"):
        check_replicates(10**9, 1024, 2000)
    with pytest.raises(PlissInputError, match="replicates: expected"):
        check_replicates(0, 1024, 2000)
    alpha = np.full(1024, 0.5)
    with pytest.raises(PlissInputError, match="1,000,000,000 bootstrap segments"):
        null_statistics(alpha, DCMModel(alpha0=alpha), total=2000, replicates=10**9, rng=0)


def test_the_labeler_refuses_its_replicates_at_once():
    from pliss.places import PlaceLabeler

    with pytest.raises(PlissInputError, match="100,000 bootstrap segments"):
        PlaceLabeler(alpha0=np.full(1024, 0.5), calibration_replicates=100_000)
    with pytest.raises(PlissInputError, match="calibration_replicates: expected"):
        PlaceLabeler(alpha0=np.full(8, 0.5), calibration_replicates=0)
    with pytest.raises(PlissInputError, match="alpha0"):  # named, before the replicates
        PlaceLabeler(alpha0=0.5)


def test_calibration_reports_progress_per_place_and_the_prior(world):
    from pliss.places.novelty import calibrate_places

    _, places, _ = world
    steps = []
    quiet = calibrate_places(places, replicates=20, rng=3)
    counted = calibrate_places(places, replicates=20, rng=3, progress=steps.append)
    assert steps == [1] * (places.n_labels + 1)
    assert np.array_equal(quiet.thresholds, counted.thresholds)  # the same draws


def test_thresholds_stored_at_other_lengths_are_calibrated_again(world):
    """A labeler tests at ``DEFAULT_LENGTHS``; thresholds stored only up to 16 frames were
    taken and, past 16, held at the 16-frame threshold (lower than the 24 and 32 ones)."""
    from pliss.places import PlaceLabeler
    from pliss.places.novelty import calibrate_places

    _, places, _ = world
    short = calibrate_places(places, replicates=20, lengths=(1, 2, 4, 8, 16), rng=3)
    assert all(c is None for c in PlaceLabeler(places=short, rng=0)._calibrations)
    assert all(c is not None for c in PlaceLabeler(places=places, rng=0)._calibrations)
