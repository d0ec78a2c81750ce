"""The novelty test at the level of held-out training visits (pliss.places.heldout)."""

from dataclasses import replace

import numpy as np
import pytest

from pliss.changepoint import DCMModel
from pliss.changepoint.polya import PolyaStatistics, fit_alpha
from pliss.errors import PlissInputError
from pliss.places import PlaceLabeler, PlaceModels, fit_place_models, make_place_stream
from pliss.places.heldout import heldout_statistics, heldout_units, level_quantiles
from pliss.places.models import DEFAULT_PRIOR_STRENGTH
from pliss.places.novelty import calibrate_places, statistic, thresholds_from
from pliss.places.synthetic import training_set


def as_lists(units):
    return [[run.tolist() for run in unit] for unit in units]


def test_units_are_groups_when_a_label_spans_several_and_visits_otherwise():
    labels = np.array([*"aabbaab", "c", "t"])
    assert as_lists(heldout_units(labels, None, ["a", "b", "c"])) == [
        [[0, 1]], [[2, 3]], [[4, 5]], [[6]], [[7]]]  # each visit; "t" is not trained
    homes = np.array([0, 0, 0, 0, 1, 1, 1, 1, 1])
    # "a" and "b" span both homes: a home is held out with all its visits.
    assert as_lists(heldout_units(labels, homes, ["a", "b", "c"])) == [
        [[0, 1], [2, 3]], [[4, 5], [6], [7]]]
    # No label spans two groups (rooms of their own Sequence): visits again.
    assert as_lists(heldout_units(labels, np.r_[0, 0, 1, 1, 2, 2, 3, 4, 4], ["a", "b"])) == [
        [[0, 1]], [[2, 3]], [[4, 5]], [[6]]]
    assert heldout_units(labels[:2], None, ["a"]) == []  # one visit: nothing left to fit
    assert heldout_units(labels[:4], np.zeros(4), ["a"]) == []


@pytest.fixture(scope="module")
def visits():
    """Three places, six training visits of 20 frames each sharing a view."""
    stream = make_place_stream(n_known=3, n_unseen=2, dim=128, frame_total=300, n_visits=16,
                               dwell=(40, 60), precision=150.0, view_concentration=1500.0,
                               rng=5)
    histograms, labels = training_set(stream, per_place=120, view_concentration=1500.0, rng=6)
    groups = np.arange(len(histograms)) // 20
    places = fit_place_models(histograms, labels, groups=groups, rng=0)
    return stream, places, (histograms, labels, groups)


def test_window_statistics_are_the_labelers_against_the_refitted_models(visits):
    _, places, (histograms, labels, groups) = visits
    segments = DCMModel(alpha0=places.alpha0, prior_strength=DEFAULT_PRIOR_STRENGTH)
    lengths = (2, 6, 32)
    stats = heldout_statistics(histograms, labels, groups, places, segments, lengths=lengths)
    # Three labels of six groups of 20 frames (one label each), a window from every frame
    # but each run's last; windows end with their run: 15 of a run's 19 reach six frames.
    assert stats.shape == (3 * 6 * 19, 3, 3)
    assert np.isfinite(stats[:, :, 0]).sum(axis=0).tolist() == [3 * 6 * 19, 3 * 6 * 15, 0]
    # The first window: label 0's first group's first six frames, against label 0's model
    # fitted to its other five groups and the other labels' models (frames thinned as in
    # training: none here).
    refit = fit_alpha(PolyaStatistics.from_histograms(histograms[20:120]), method="newton",
                      alpha_init=places.alphas[0], tol=1e-6, max_iter=200, floor=1e-3).alpha
    state = segments.prior_state()
    for row in histograms[:6]:
        state = segments.update(state, row)
    expected = statistic(segments, state, 0, np.vstack([refit, places.alphas[1:]]))
    np.testing.assert_allclose(stats[0, 1], expected, rtol=1e-6)


def test_level_quantiles_take_the_smallest_standardised_statistic():
    rng = np.random.default_rng(0)
    draws = [rng.normal(10.0, 2.0, (4000, 3)), rng.normal(-5.0, 0.5, (4000, 3))]
    n = 6000
    heldout = np.stack([
        np.column_stack([rng.normal(10.0, 2.0, n), rng.normal(14.0, 2.0, n), np.full(n, np.nan)]),
        np.column_stack([np.full(n, 100.0), np.full(n, 100.0),
                         np.r_[np.zeros(5), np.full(n - 5, np.nan)]]),
    ], axis=-1)
    q = level_quantiles(draws, heldout, 0.01)
    # The second model is far off every window: the first decides.
    assert q[0] == pytest.approx(2.326, abs=0.15)  # the normal's 99 % point
    assert q[1] == pytest.approx(2.0 + 2.326, abs=0.3)  # two sd off
    assert q[2] == q[1]  # five windows are too few: the previous length's quantile
    heldout[:, 0, 1] = -5.0  # now the second model fits every window at its mean
    assert level_quantiles(draws, heldout, 0.01)[0] == pytest.approx(0.0, abs=0.05)
    assert np.isnan(level_quantiles(draws, heldout[:19], 0.01)).all()
    with pytest.raises(PlissInputError,
                       match=r"heldout \(--heldout-null\): no label has two visits"):
        level_quantiles(draws, np.empty((0, 3, 2)), 0.01)


def test_thresholds_are_never_below_the_bootstraps():
    rng = np.random.default_rng(1)
    draws = rng.normal(0.0, 1.0, (5000, 3))
    plain = thresholds_from(draws, 0.01)
    raised = thresholds_from(draws, 0.01, np.array([np.nan, 0.0, 4.0]))
    assert raised[0] == plain[0] and raised[1] == plain[1]
    assert raised[2] == pytest.approx(draws[:, 2].mean() + 4.0 * draws[:, 2].std())


def test_heldout_level_keeps_known_visits_and_finds_unseen_places(visits):
    """On visits sharing a view the null of independent frames makes new places of known
    rooms; at the held-out level known rooms stay known and both unseen places are found."""
    stream, places, heldout = visits
    counts = {}
    for name, options in (("independent", {}), ("heldout", {"heldout": heldout})):
        calibrated = calibrate_places(places, replicates=200, rng=0, **options)
        labeler = PlaceLabeler(places=calibrated, heldout_null=name == "heldout",
                               calibration_replicates=200, rng=0)
        labels = np.array([labeler.update(h).label for h in stream.histograms])
        known = np.char.startswith(stream.labels, "place-")
        new = np.char.startswith(labels, "new-")
        counts[name] = (np.mean(labels[known] == stream.labels[known]),
                        {lab for lab in labels[known & new]},
                        [np.mean(new[stream.labels == u]) for u in ("unseen-0", "unseen-1")])
    assert counts["independent"][0] < 0.8 and len(counts["independent"][1]) >= 3
    accuracy, false_places, found = counts["heldout"]
    assert accuracy >= 0.95 and len(false_places) <= 1
    assert min(found) >= 0.8


def test_models_keep_the_quantiles_and_the_labeler_asks_for_them(visits, tmp_path):
    _, places, heldout = visits
    calibrated = calibrate_places(places, replicates=50, heldout=heldout, rng=0)
    assert calibrated.heldout_quantiles.shape == calibrated.threshold_lengths.shape
    path = tmp_path / "models.npz"
    calibrated.save(path)
    loaded = PlaceModels.load(path)
    np.testing.assert_array_equal(loaded.heldout_quantiles, calibrated.heldout_quantiles)
    assert loaded.thresholds_hold_for(0.01, DEFAULT_PRIOR_STRENGTH, heldout=True)
    assert not loaded.thresholds_hold_for(0.01, DEFAULT_PRIOR_STRENGTH)
    # Stored thresholds serve the null they were set for; the other calibrates again.
    assert all(c is not None for c in PlaceLabeler(places=loaded, heldout_null=True,
                                                   rng=0)._calibrations)
    assert all(c is None for c in PlaceLabeler(places=loaded, rng=0)._calibrations)
    with pytest.raises(PlissInputError, match=r"heldout_null \(--heldout-null\): .*unsupervised"):
        PlaceLabeler(alpha0=places.alpha0, heldout_null=True, rng=0)
    with pytest.raises(PlissInputError,
                       match=r"heldout_null \(--heldout-null\): .*train them with --heldout-null"):
        PlaceLabeler(places=places, heldout_null=True, rng=0)
    with pytest.raises(PlissInputError, match=r"heldout_null: .*null of independent frames"):
        PlaceLabeler(places=loaded, heldout_null=True, shared_views=True, rng=0)
    with pytest.raises(PlissInputError, match="heldout_quantiles"):
        arrays = dict(np.load(path))
        arrays["heldout_quantiles"] = arrays["heldout_quantiles"][:3]
        np.savez(tmp_path / "bad.npz", **arrays)
        PlaceModels.load(tmp_path / "bad.npz")


def test_a_discovered_place_is_calibrated_at_the_held_out_level(visits):
    _, places, heldout = visits
    calibrated = calibrate_places(places, replicates=100, heldout=heldout, rng=0)
    # Training stores the prior's thresholds at the held-out level: the same bootstrap draws
    # (the held-out statistics draw no random numbers) raised where the level is known.
    bootstrap = calibrate_places(places, replicates=100, rng=0).prior_thresholds
    assert np.all(calibrated.prior_thresholds >= bootstrap)
    assert np.any(calibrated.prior_thresholds > bootstrap)
    # A labeler calibrating the prior itself (models without its thresholds) does the same.
    lazy = replace(calibrated, prior_thresholds=None)
    raised = PlaceLabeler(places=lazy, heldout_null=True, calibration_replicates=300, rng=0)
    plain = PlaceLabeler(places=replace(lazy, heldout_quantiles=None),
                         calibration_replicates=300, rng=0)
    for labeler in (raised, plain):
        labeler.frame_total = 300
    assert np.all(raised._default_calibration().thresholds[4:]
                  >= plain._default_calibration().thresholds[4:])
    assert np.any(raised._default_calibration().thresholds[4:]
                  > plain._default_calibration().thresholds[4:])
