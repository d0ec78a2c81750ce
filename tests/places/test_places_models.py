"""Place models: fitting, the file format, and the calibrated novelty test."""

from dataclasses import replace

import numpy as np
import pytest

import pliss.places.labeler as labeler_module
from pliss.changepoint import DCMModel
from pliss.errors import PlissInputError
from pliss.places import PlaceModels, fit_place_models, make_place_stream
from pliss.places.bootstrap import null_statistics
from pliss.places.frames import thin_histograms
from pliss.places.labeler import PlaceLabeler
from pliss.places.models import DEFAULT_PRIOR_STRENGTH
from pliss.places.novelty import calibrate, calibrate_places
from pliss.places.prior import (
    learn_prior,
    stream_view_ratio,
    unsupervised_prior,
    view_tiles,
)
from pliss.places.synthetic import sample_histograms, training_set
from pliss.places.views import estimate_view_ratio


def test_fit_recovers_place_parameters(world):
    stream, places, _ = world
    for name, alpha in zip(places.names, places.alphas, strict=True):
        truth = stream.alphas[name]
        # Word proportions within 0.12 in L1 (measured 0.086-0.093; two places lie 0.80
        # apart), precision within 10 % (measured 1.7-6.2 %).
        assert np.abs(alpha / alpha.sum() - truth / truth.sum()).sum() < 0.12
        assert alpha.sum() == pytest.approx(truth.sum(), rel=0.10)
    assert "transition" not in places.names


def test_transition_frames_are_left_out_unless_asked(world):
    _, _, (histograms, labels) = world
    labels = labels.astype("<U16")
    labels[:10] = "transition"
    assert "transition" not in fit_place_models(histograms, labels, rng=0).names
    assert "transition" in fit_place_models(histograms, labels, include=("transition",),
                                            rng=0).names
    with pytest.raises(PlissInputError, match=r"include \(--include\): no frame is labeled "
                                              r"\['doorway'\]; the labels are \['place-0', "):
        fit_place_models(histograms, labels, include=("doorway",), rng=0)


def test_what_cannot_be_fitted_is_refused(world):
    # All-zero rows fitted every alpha to the floor, one frame gave a prior of 1e8.
    _, _, (histograms, labels) = world
    empty = histograms.copy()
    empty[[3, 7]] = 0
    with pytest.raises(PlissInputError, match=r"histograms: expected counts in every row, got "
                                              r"none in 2 row\(s\), first 3"):
        fit_place_models(empty, labels, rng=0)
    with pytest.raises(PlissInputError, match=r"histograms: the prior is fitted to 2 frames or "
                                              r"more, got 1"):
        fit_place_models(histograms[:1], labels[:1], rng=0)


def test_save_load_round_trip(tmp_path, world):
    _, places, _ = world
    path = tmp_path / "places.npz"
    places.save(path)
    loaded = PlaceModels.load(path)
    assert loaded.names == places.names
    np.testing.assert_array_equal(loaded.alphas, places.alphas)
    np.testing.assert_array_equal(loaded.thresholds, places.thresholds)
    np.testing.assert_array_equal(loaded.train_counts, places.train_counts)
    assert loaded.threshold_prior_strength == places.threshold_prior_strength
    assert places.prior_thresholds.shape == places.threshold_lengths.shape
    np.testing.assert_array_equal(loaded.prior_thresholds, places.prior_thresholds)
    arrays = dict(np.load(path))
    arrays["prior_thresholds"] = arrays["prior_thresholds"][:2]
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(PlissInputError, match=r"'prior_thresholds': expected shape \(10,\) "
                                              r"\(threshold_lengths \[.*\]\), got \(2,\)"):
        PlaceModels.load(tmp_path / "bad.npz")
    # Files written before the prior's thresholds were stored load without them.
    del arrays["prior_thresholds"]
    np.savez(tmp_path / "older.npz", **arrays)
    assert PlaceModels.load(tmp_path / "older.npz").prior_thresholds is None


@pytest.mark.parametrize("field, change, message", [
    ("thresholds", lambda a: a[:, :5], r"'thresholds': expected shape \(5, 10\)"),
    ("thresholds", lambda a: np.where(a == a[1, 2], np.nan, a), r"'thresholds': expected "
                                                                 r"numbers, got NaN at \[1, 2\]"),
    ("threshold_lengths", lambda a: a[:4], r"'thresholds': expected shape \(5, 4\)"),
    ("threshold_lengths", lambda a: a[::-1], r"'threshold_lengths': expected increasing whole "
                                             r"frame counts >= 1 \(M,\), got \[32, "),
    ("threshold_lengths", lambda a: np.where(a == a[3], np.nan, a), r"'threshold_lengths'"),
    ("threshold_lengths", lambda a: a[None], r"'threshold_lengths'"),
    ("threshold_lengths", lambda a: a - a[0], r"'threshold_lengths'"),
    ("heldout_quantiles", lambda a: np.full(3, np.nan), r"'heldout_quantiles': expected shape"),
    ("prior_thresholds", lambda a: np.where(a == a[2], np.nan, a), r"'prior_thresholds': "
                                                                   r"expected numbers, got NaN"),
    ("significance", lambda a: np.array(2.0), r"'significance': expected a level in \(0, 1\), "
                                              r"got 2.0"),
    ("alphas", lambda a: np.where(a == a[2, 7], -1.0, a), r"'alphas': expected values > 0, got "
                                                          r"-1.0 at \[2, 7\]"),
    ("alpha0", lambda a: np.where(a == a[3], 0.0, a), r"'alpha0': expected values > 0, got 0.0 "
                                                      r"at \[3\]"),
    # The counts a labeler's calibrations and thinning read (loaded unchecked, they failed in
    # the labeler as an IndexError or set a frame total of -5).
    ("train_counts", lambda a: a[:1], r"'train_counts': expected one count per label \(5\), "
                                      r"got 1"),
    ("train_visits", lambda a: a - 100, r"train_visits: expected non-negative values"),
    ("train_visits", lambda a: a + 0.5, r"train_visits: expected whole"),
    ("frame_total", lambda a: np.array(-5.0), r"'frame_total': expected a number >= 0, got -5.0"),
    ("max_total", lambda a: np.array(3.7), r"'max_total': expected an integer >= 1, got 3.7"),
    ("max_total", lambda a: np.array("many"), r"'max_total': expected an integer >= 1"),
])
def test_stored_thresholds_are_checked_when_read(tmp_path, world, field, change, message):
    # Such files failed at the first novelty test, inside numpy (thresholds of 5 lengths at
    # 10 gave "fp and xp are not of the same length"), or tested at a level of 200 %.
    _, places, _ = world
    path = tmp_path / "places.npz"
    replace(places, heldout_quantiles=np.zeros(places.threshold_lengths.size)).save(path)
    assert PlaceModels.load(path).thresholds.shape == (5, 10)
    arrays = dict(np.load(path))
    arrays[field] = change(arrays[field])
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(PlissInputError, match=message) as raised:
        PlaceModels.load(tmp_path / "bad.npz")
    assert "bad.npz" in str(raised.value)


def test_a_heldout_level_short_of_windows_round_trips_as_nan(tmp_path):
    # With too few held-out windows the level is NaN at some lengths (the novelty test then
    # keeps the bootstrap's threshold there): such files are written by training, and read.
    stream = make_place_stream(n_known=3, n_unseen=0, dim=64, frame_total=300, n_visits=6,
                               dwell=(40, 60), precision=150.0, rng=5)
    histograms, labels = training_set(stream, per_place=6, rng=6)
    groups = np.arange(len(histograms)) // 3
    places = fit_place_models(histograms, labels, groups=groups, rng=0)
    places = calibrate_places(places, replicates=50, heldout=(histograms, labels, groups), rng=0)
    assert np.isnan(places.heldout_quantiles).all()
    places.save(tmp_path / "places.npz")
    np.testing.assert_array_equal(PlaceModels.load(tmp_path / "places.npz").heldout_quantiles,
                                  places.heldout_quantiles)


def test_corrupt_or_foreign_files_raise(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(PlissInputError, match="cannot read place models"):
        PlaceModels.load(bad)
    np.savez(tmp_path / "other.npz", format=np.array("something-else"))
    with pytest.raises(PlissInputError, match="format"):
        PlaceModels.load(tmp_path / "other.npz")
    np.savez(tmp_path / "shape.npz", format=np.array("pliss-places"), version=np.array(1),
             names=np.array(["a", "b"]), alphas=np.ones((3, 4)), alpha0=np.ones(4))
    with pytest.raises(PlissInputError, match="expected shape"):
        PlaceModels.load(tmp_path / "shape.npz")
    np.savez(tmp_path / "newer.npz", format=np.array("pliss-places"), version=np.array(2),
             names=np.array(["a"]), alphas=np.ones((1, 4)), alpha0=np.ones(4))
    with pytest.raises(PlissInputError, match=r"'version': this reader knows versions 1 to 1, "
                                              r"got 2"):
        PlaceModels.load(tmp_path / "newer.npz")


def test_mismatched_labels_are_rejected(world):
    _, _, (histograms, labels) = world
    with pytest.raises(PlissInputError, match="labels"):
        fit_place_models(histograms, labels[:-1])
    with pytest.raises(PlissInputError, match="non-negative"):
        fit_place_models(-histograms, labels)


def test_calibrated_false_rejection_rate_matches_significance(world):
    """On segments drawn from a known model, the test rejects ~1% of the time (and the
    uncorrected chi-square threshold does not)."""
    _, places, _ = world
    alpha = places.alphas[0]
    model = DCMModel(alpha0=places.alpha0)
    calibration = calibrate(alpha, model, total=400, significance=0.01, replicates=1500, rng=1)
    fresh = null_statistics(alpha, model, total=400, replicates=2500, rng=2)
    rates = (fresh > calibration.thresholds).mean(axis=0)
    assert np.all((rates >= 0.005) & (rates <= 0.02)), rates
    chi_square = (fresh > calibration.chi_square_threshold).mean(axis=0)
    assert np.abs(chi_square - 0.01).max() > 0.01 or chi_square.min() < 0.002, chi_square
    assert np.all(np.diff(calibration.thresholds) > 0)


def test_thinning_is_a_seeded_subsample_of_each_frame():
    rng = np.random.default_rng(0)
    p = rng.dirichlet(np.full(64, 0.3))
    histograms = rng.multinomial(20_000, p, size=30)
    histograms[0] = 0  # an empty frame and a small one stay as they are
    histograms[1] = rng.multinomial(500, p)
    thinned = thin_histograms(histograms, 2_000, rng=7)
    np.testing.assert_array_equal(thinned, thin_histograms(histograms, 2_000, rng=7))
    np.testing.assert_array_equal(thinned[:2], histograms[:2])
    assert (thinned[2:].sum(axis=1) == 2_000).all()
    assert (thinned <= histograms).all()  # features are kept, never invented
    # Unbiased: on average a word keeps its share of the frame.
    shares = thinned[2:].sum(axis=0) / thinned[2:].sum()
    assert np.abs(shares - histograms[2:].sum(axis=0) / histograms[2:].sum()).sum() < 0.03


def test_thinned_frames_of_one_place_recover_its_dcm():
    # Frames with their own word proportions (a DCM of precision 300), 50,000 features each:
    # thinned to 1,000 they are DCM draws of 1,000 counts, and the fit finds the precision.
    rng = np.random.default_rng(1)
    alpha = rng.dirichlet(np.full(128, 2.0)) * 300.0
    frames = np.array([rng.multinomial(50_000, rng.dirichlet(alpha)) for _ in range(200)])
    places = fit_place_models(thin_histograms(frames, 1_000, rng=2), np.array(["a"] * 200),
                              max_total=None, rng=0)
    assert places.alphas[0].sum() == pytest.approx(300.0, rel=0.15)


def test_stored_thresholds_hold_for_the_labelers_estimator(world):
    """The statistic's null distribution depends on the segment estimator's regularisation:
    thresholds stored at training hold for the labeler's, and another needs its own."""
    _, places, _ = world
    assert places.threshold_prior_strength == DEFAULT_PRIOR_STRENGTH
    alpha, frames = places.alphas[0], int(places.train_counts[0])

    def rejection_rates(prior_strength):
        model = DCMModel(alpha0=places.alpha0, prior_strength=prior_strength)
        fresh = null_statistics(alpha, model, total=400, replicates=600,
                                training_frames=frames, rng=5)
        return (fresh > places.thresholds[0]).mean(axis=0)

    assert rejection_rates(DEFAULT_PRIOR_STRENGTH).max() <= 0.05  # 150 draws: a rough quantile
    assert rejection_rates(1.0).max() > 0.2  # far from the 1 % the test promises
    # So a labeler running another estimator does not use the stored thresholds.
    assert all(c is not None for c in PlaceLabeler(places=places, rng=0)._calibrations)
    assert all(c is None for c in PlaceLabeler(places=places, prior_strength=1.0,
                                               rng=0)._calibrations)
    assert all(c is None for c in PlaceLabeler(places=places, significance=0.05,
                                               rng=0)._calibrations)


def test_the_prior_is_calibrated_in_training_not_at_the_first_test(world, monkeypatch):
    """Training stores the prior's thresholds, so a labeler does not stop at its first novelty
    test to bootstrap them; they are those the labeler would find, up to the bootstrap."""
    stream, places, _ = world
    labeler = PlaceLabeler(places=places, rng=0)
    stored = labeler._default
    np.testing.assert_array_equal(stored.thresholds, places.prior_thresholds)
    np.testing.assert_array_equal(stored.lengths, places.threshold_lengths)
    lazy = PlaceLabeler(places=replace(places, prior_thresholds=None),
                        calibration_replicates=600, rng=0)
    assert lazy._default is None
    computed = lazy._default_calibration().thresholds
    # 150 draws at training against 600: the 99th percentiles agree to a few per cent.
    np.testing.assert_allclose(places.prior_thresholds, computed, rtol=0.1)
    # Not for another prior, nor for a test the labels' thresholds do not hold for.
    other_prior = PlaceLabeler(places=places, alpha0=places.alpha0 * 2.0, rng=0)
    assert other_prior._default is None and other_prior._calibrations[0] is not None
    assert PlaceLabeler(places=places, significance=0.05, rng=0)._default is None
    assert PlaceLabeler(places=places, shared_views=True, rng=0)._default is None
    # Nor for frames of other totals: given, or thinned otherwise than the models' were.
    for other in ({"frame_total": int(places.frame_total) // 2}, {"max_total": None},
                  {"max_total": int(places.frame_total) // 2}):
        labeler_other = PlaceLabeler(places=places, rng=0, **other)
        assert labeler_other._default is None
        assert labeler_other._calibrations == [None] * places.n_labels
    thinned = PlaceLabeler(places=places, max_total=int(places.frame_total) // 2, rng=0)
    thinned.update(stream.histograms[0])
    assert thinned.frame_total == int(places.frame_total) // 2  # learnt from its first frame
    assert PlaceLabeler(places=places, frame_total=int(places.frame_total), rng=0)._default
    # A run that discovers places never calibrates the prior.
    calls = []
    original = labeler_module.calibrate
    monkeypatch.setattr(labeler_module, "calibrate",
                        lambda alpha, *a, **k: calls.append(alpha) or original(alpha, *a, **k))
    first_unseen = int(np.flatnonzero(np.char.startswith(stream.labels, "unseen"))[0])
    results = [labeler.update(h) for h in stream.histograms[: first_unseen + 40]]
    assert any(r.new_place for r in results)
    assert labeler._default is stored
    assert not any(np.array_equal(alpha, places.alpha0) for alpha in calls)


def _visits(alpha, concentration, n_visits, frames, rng):
    return np.vstack([sample_histograms(alpha, frames, 400, rng, concentration)
                      for _ in range(n_visits)])


def test_view_ratio_is_estimated_from_consecutive_frames(world):
    """Frames of one visit sharing a view give a view ratio that, carried over to the fitted
    model, is the view's precision, without the bias of a maximum-likelihood fit to each
    8-frame window (1.4-1.9 times the truth at 1,000, diverging at 3,000); independent frames
    give a ratio of 1."""
    stream, places, (histograms, labels) = world
    rng = np.random.default_rng(3)
    alpha = stream.alphas["place-0"]
    for truth in (300.0, 1000.0, 3000.0):
        visits = _visits(alpha, truth, 10, 16, rng)
        names = np.array(["a"] * len(visits))
        fitted = fit_place_models(visits, names, rng=0)
        assert fitted.view_ratio == estimate_view_ratio(visits, names)
        assert 0.75 * truth < fitted.view_concentrations()[0] < 1.25 * truth
    # Each run of consecutive frames of a label (and a group) is a visit.
    assert list(fit_place_models(visits, names, rng=0).train_visits) == [1]
    groups = np.arange(len(visits)) // 16
    assert list(fit_place_models(visits, names, groups=groups, rng=0).train_visits) == [10]
    # Independent frames: windows vary as the place does.
    assert 0.98 < estimate_view_ratio(histograms, labels) < 1.02
    assert places.view_ratio == estimate_view_ratio(histograms, labels)
    np.testing.assert_allclose(places.view_concentrations(),
                               (places.alphas.sum(axis=1) + 1.0) * places.view_ratio - 1.0)
    with pytest.raises(PlissInputError, match="window: expected an integer >= 2, got 1"):
        estimate_view_ratio(visits, names, window=1)
    # Runs break at a label or group change, transition frames are skipped, and too short
    # runs give no estimate.
    short = np.array(["a", "b"] * 40)
    assert estimate_view_ratio(visits[:80], short) is None
    assert estimate_view_ratio(visits[:80], np.array(["transition"] * 80)) is None
    assert estimate_view_ratio(visits[:80], names[:80], groups=np.arange(80)) is None
    with pytest.raises(PlissInputError, match="groups: expected 80"):
        estimate_view_ratio(visits[:80], names[:80], groups=np.arange(3))


def test_a_null_whose_frames_share_a_view_keeps_the_level_on_such_segments(world):
    """Segments whose frames share a view are rejected at about the significance by
    thresholds calibrated for them, and many times more often by thresholds calibrated on
    independent frames (the failure the shared-view null mends)."""
    _, places, _ = world
    alpha = places.alphas[0]
    model = DCMModel(alpha0=places.alpha0)
    shared = calibrate(alpha, model, total=400, replicates=1500, view_concentration=1000.0,
                       rng=1)
    independent = calibrate(alpha, model, total=400, replicates=1500, rng=1)
    fresh = null_statistics(alpha, model, total=400, replicates=2500, view_concentration=1000.0,
                            rng=2)
    rates = (fresh > shared.thresholds).mean(axis=0)
    assert np.all((rates >= 0.004) & (rates <= 0.02)), rates
    # One frame is one view either way; from two frames on, the shared view shows.
    assert (fresh > independent.thresholds).mean(axis=0)[1:].min() > 0.5
    assert np.all(shared.thresholds > independent.thresholds)


def test_view_ratio_round_trips_and_is_checked(tmp_path, world):
    _, places, _ = world
    path = tmp_path / "places.npz"
    replace(places, view_ratio=1.25, threshold_view_ratio=1.5, train_visits=np.arange(5)).save(path)
    assert PlaceModels.load(path).view_ratio == 1.25
    assert list(PlaceModels.load(path).train_visits) == [0, 1, 2, 3, 4]
    assert PlaceModels.load(path).threshold_view_ratio == 1.5
    replace(places, view_ratio=None).save(path)
    assert PlaceModels.load(path).view_ratio is None
    with np.load(path) as data:
        fields = dict(data)
    np.savez(tmp_path / "bad.npz", **fields, view_ratio=np.array(-2.0))
    with pytest.raises(PlissInputError, match=r"view_ratio.*expected a value > 0"):
        PlaceModels.load(tmp_path / "bad.npz")
    # A file of the earlier kind: its view concentration is not a ratio, and thresholds it
    # calibrated for shared views held for another null.
    np.savez(tmp_path / "old.npz", **fields, view_concentration=np.array(800.0),
             threshold_view_concentration=np.array(800.0))
    old = PlaceModels.load(tmp_path / "old.npz")
    assert old.view_ratio is None and old.thresholds is None
    assert PlaceModels.load(path).thresholds is not None


def test_a_streams_view_ratio_is_its_consecutive_frames_likeness(world):
    """An unlabeled stream of one place's visits gives the view ratio its labels would;
    independent frames give about 1; windows of consecutive frames drawn from a longer
    stream give it too when each is a group."""
    stream, _, _ = world
    rng = np.random.default_rng(4)
    alpha = stream.alphas["place-0"]
    visits = _visits(alpha, 1000.0, 10, 16, rng)
    labeled = estimate_view_ratio(visits, np.array(["a"] * len(visits)))
    assert stream_view_ratio(visits) == pytest.approx(labeled) and labeled > 1.5
    independent = sample_histograms(alpha, 160, 400, rng)
    assert 0.9 < stream_view_ratio(independent) < 1.1
    groups = np.arange(len(visits)) // 8
    assert stream_view_ratio(visits, groups) == pytest.approx(labeled, rel=0.2)
    assert stream_view_ratio(visits[:5]) is None  # no window of 8 frames


def test_the_unsupervised_prior_is_fitted_to_a_sample_of_the_stream(world):
    stream, _, _ = world
    h = stream.histograms
    alpha0, view_ratio = unsupervised_prior(h, sample=40, rng=np.random.default_rng(3))
    rng = np.random.default_rng(3)
    rows = np.sort(rng.choice(len(h), 40, replace=False))
    assert np.array_equal(alpha0, learn_prior(h[rows]))
    assert view_ratio == stream_view_ratio(h)
    # With tiles: the view ratio of five tiles of 8 consecutive frames (as pliss run and
    # pliss label measure it), near the whole stream's.
    same, tiled = unsupervised_prior(h, sample=40, tiles=True, rng=np.random.default_rng(3))
    tiles, groups = view_tiles(len(h), 40, rng)
    assert len(tiles) == 40 and np.all(np.diff(tiles)[np.diff(groups) == 0] == 1)
    assert np.array_equal(same, alpha0) and tiled == stream_view_ratio(h[tiles], groups)
    assert tiled == pytest.approx(view_ratio, rel=0.5)
    everything, _ = unsupervised_prior(h, sample=10 * len(h), rng=0)  # fewer frames: all
    assert np.array_equal(everything, learn_prior(h))
    with pytest.raises(PlissInputError, match="histograms"):
        unsupervised_prior(np.zeros((3,)), rng=0)


def test_meta_holding_numpy_values_is_saved_as_their_values(tmp_path, world):
    """A numpy scalar in meta had raised json's bare 'int64 is not JSON serializable'."""
    _, places, _ = world
    tagged = replace(places, meta={"seed": np.int64(3), "levels": np.arange(2),
                                   "source": tmp_path / "homes"})
    tagged.save(tmp_path / "places.npz")
    assert PlaceModels.load(tmp_path / "places.npz").meta == {
        "seed": 3, "levels": [0, 1], "source": str(tmp_path / "homes")}
    with pytest.raises(PlissInputError, match=r"meta: expected JSON values .* got object"):
        replace(places, meta={"x": object()}).save(tmp_path / "other.npz")
    assert not (tmp_path / "other.npz").exists()
