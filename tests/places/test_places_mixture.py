"""Places as mixtures of their training frames' views."""

import re
from dataclasses import replace

import numpy as np
import pytest
from scipy.special import logsumexp

from pliss.changepoint.polya import dcm_log_pmf_sparse
from pliss.errors import PlissInputError
from pliss.places import PlaceLabeler, PlaceModels, fit_place_models
from pliss.places.mixture import (
    MAX_VIEW_RATIO,
    TrainingViews,
    ViewMixture,
    leave_one_out_view_ratio,
)
from pliss.places.synthetic import sample_histograms
from pliss.places.views import view_concentration

DIM = 96
TOTAL = 400


@pytest.fixture(scope="module")
def world():
    """Four places of two views each, ``u (1 + d s_k)`` and ``u (1 - d s_k)`` with ``s_k`` a
    random sign per word: every place's mean is ``u``, so only their views tell them apart.
    Runs of 20 frames per view, each frame ``DCM(c theta)`` of its view."""
    rng = np.random.default_rng(11)
    mean = rng.dirichlet(np.full(DIM, 2.0))
    histograms, labels = [], []
    for k in range(4):
        signs = rng.choice([-1.0, 1.0], DIM)
        for side in (1.0, -1.0):
            theta = mean * (1.0 + 0.8 * side * signs)
            theta /= theta.sum()
            histograms.append(sample_histograms(4000.0 * theta, 20, TOTAL, rng))
            labels += [f"place-{k}"] * 20
    return np.vstack(histograms), np.array(labels)


def test_mixture_equals_the_views_likelihoods_averaged(world):
    histograms, labels = world
    places = fit_place_models(histograms[::2], labels[::2], keep_views=True, rng=0)
    mixture = ViewMixture.of(places)
    concentrations = view_concentration(places.alphas.sum(axis=1), places.views.ratio)
    views = places.views
    for x in histograms[1:40:7]:
        expected = []
        for label in range(places.n_labels):
            counts = views.counts[views.labels == label]
            alpha = places.alphas[label]
            theta = (counts + alpha) / (counts.sum(axis=1) + alpha.sum())[:, None]
            per_view = dcm_log_pmf_sparse(x, concentrations[label] * theta)
            expected.append(logsumexp(per_view) - np.log(counts.shape[0]))
        np.testing.assert_allclose(mixture.log_likelihood(x), expected, rtol=1e-10)


def test_views_recognise_frames_a_single_dcm_confuses(world):
    histograms, labels = world
    train = np.arange(len(labels)) % 2 == 0
    places = fit_place_models(histograms[train], labels[train], keep_views=True, rng=0)
    names = np.array(places.names)
    mixture = ViewMixture.of(places)
    tested = histograms[~train]
    single = np.mean(names[[np.argmax(dcm_log_pmf_sparse(x, places.alphas)) for x in tested]]
                     == labels[~train])
    mixed = np.mean(names[[np.argmax(mixture.log_likelihood(x)) for x in tested]]
                    == labels[~train])
    assert mixed >= 0.95
    assert single <= 0.6


def test_labeler_scores_trained_places_by_their_views(world):
    histograms, labels = world
    train = np.arange(len(labels)) % 2 == 0
    kept = fit_place_models(histograms[train], labels[train], keep_views=True, rng=0)
    plain = fit_place_models(histograms[train], labels[train], rng=0)
    accuracy = {}
    for name, places in (("views", kept), ("plain", plain)):
        labeler = PlaceLabeler(places=places, n_particles=30, calibration_replicates=50, rng=0)
        mixture = labeler.model.views
        assert (mixture is not None) == (name == "views")
        found = [labeler.update(h).label for h in histograms[~train]]
        accuracy[name] = np.mean(np.array(found) == labels[~train])
    # A few frames at each of the three changes go to the place before it.
    assert accuracy["views"] >= 0.8
    assert accuracy["plain"] <= accuracy["views"] - 0.2


def test_views_survive_save_and_load(world, tmp_path):
    histograms, labels = world
    places = fit_place_models(histograms, labels, keep_views=True, rng=0)
    path = tmp_path / "model.npz"
    places.save(path)
    loaded = PlaceModels.load(path)
    np.testing.assert_array_equal(loaded.views.counts, places.views.counts)
    np.testing.assert_array_equal(loaded.views.labels, places.views.labels)
    assert loaded.views.ratio == places.views.ratio
    assert places.views.counts.shape == (len(labels), DIM)
    assert np.all(np.bincount(places.views.labels) == [np.sum(labels == n) for n in places.names])
    fit_place_models(histograms, labels, rng=0).save(path)
    assert PlaceModels.load(path).views is None


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"view_counts": np.zeros((2, DIM), np.int32)}, "both or neither"),
        ({"view_counts": np.zeros((2, DIM)), "view_labels": np.zeros(2, int)}, "integer counts"),
        ({"view_counts": np.zeros((2, DIM - 1), int), "view_labels": np.zeros(2, int)},
         f"(V, {DIM})"),
        ({"view_counts": np.zeros((2, DIM), int), "view_labels": np.zeros(3, int)},
         "2 label indices"),
        ({"view_counts": np.zeros((2, DIM), int), "view_labels": np.array([1, 0])},
         "increasing order"),
        ({"view_counts": np.zeros((2, DIM), int), "view_labels": np.array([0, 0])},
         "every label 0..1"),
        ({"view_counts": -np.ones((2, DIM), int), "view_labels": np.array([0, 1])},
         "counts >= 0"),
        ({"view_counts": np.zeros((2, DIM), int), "view_labels": np.array([0, 1]),
          "view_mixture_ratio": np.array(0.5)}, "'view_mixture_ratio': expected a ratio in"),
        ({"view_counts": np.zeros((2, DIM), int), "view_labels": np.array([0, 1]),
          "view_mixture_ratio": np.array(np.nan)}, "'view_mixture_ratio': expected a ratio"),
        ({"view_counts": np.zeros((2, DIM), int), "view_labels": np.array([0, 1]),
          "view_mixture_ratio": np.array([2.0, 3.0])}, "'view_mixture_ratio': expected one number"),
        ({"view_counts": np.zeros((2, DIM), int), "view_labels": np.array([0, 1]),
          "view_mixture_ratio": np.array("two")}, "'view_mixture_ratio': expected one number"),
    ],
)
def test_bad_views_in_a_file_are_named(world, tmp_path, fields, message):
    histograms, labels = world
    places = fit_place_models(histograms[labels < "place-2"], labels[labels < "place-2"], rng=0)
    path = tmp_path / "model.npz"
    places.save(path)
    with np.load(path) as stored:
        arrays = dict(stored)
    arrays.update(fields)
    np.savez(path, **arrays)
    with pytest.raises(PlissInputError, match=re.escape(message)):
        PlaceModels.load(path)


def test_views_need_runs_to_measure_a_view():
    rng = np.random.default_rng(0)
    histograms = rng.integers(0, 5, size=(6, DIM))
    labels = np.array(["a", "b"] * 3)  # no run of consecutive frames of one label
    with pytest.raises(PlissInputError, match="keep_views"):
        fit_place_models(histograms, labels, keep_views=True, rng=0)


def test_a_mixture_needs_a_view_of_every_place():
    views = TrainingViews(counts=np.ones((2, 4), np.int32), labels=np.array([0, 0]))
    with pytest.raises(PlissInputError, match=r"every label 0\.\.1"):
        ViewMixture(views, np.ones((2, 4)), np.ones(2))


def test_views_of_a_very_precise_place_keep_their_digits():
    """Views of precision 1e9 (a place whose frames barely vary) hold words of alpha far
    above 100, where lgamma(alpha + x) - lgamma(alpha) cancels: the series takes them."""
    rng = np.random.default_rng(3)
    counts = rng.multinomial(300, rng.dirichlet(np.full(DIM, 0.5)), size=5).astype(np.int32)
    alphas = rng.gamma(1.0, 1.0, size=(2, DIM)) + 0.1
    concentrations = np.array([1e9, 50.0])
    mixture = ViewMixture(TrainingViews(counts, np.array([0, 0, 0, 1, 1])), alphas,
                          concentrations)
    assert np.any(mixture.alphas > 1e6) and np.any(mixture.alphas < 100)
    x = counts[1]
    expected = [logsumexp(dcm_log_pmf_sparse(x, mixture.alphas[rows])) - np.log(rows.size)
                for rows in (np.arange(3), np.arange(3, 5))]
    np.testing.assert_allclose(mixture.log_likelihood(x), expected, rtol=1e-12)


def test_views_without_a_view_ratio_are_refused(world):
    histograms, labels = world
    places = fit_place_models(histograms, labels, keep_views=True, rng=0)
    older = replace(places, views=replace(places.views, ratio=None))  # views kept before
    with pytest.raises(PlissInputError, match="view_ratio"):
        PlaceLabeler(places=replace(older, view_ratio=None), n_particles=10)
    # Their own ratio serves without the models' view_ratio; older views take the models'.
    PlaceLabeler(places=replace(places, view_ratio=None), n_particles=10)
    np.testing.assert_allclose(ViewMixture.of(older).alphas.sum(axis=1),
                               places.view_concentrations()[places.views.labels])


def test_the_views_ratio_maximises_the_left_out_frames_likelihood(world):
    """The ratio :func:`leave_one_out_view_ratio` finds scores the frames it leaves out
    better than a ratio a quarter or half as large or twice as large, and predicts new frames
    of the same views (the odd frames) better than the models' view_ratio does."""
    histograms, labels = world
    places = fit_place_models(histograms[::2], labels[::2], keep_views=True, rng=0)
    views, alphas = places.views, places.alphas
    precision = alphas.sum(axis=1)

    def left_out(ratio):
        total = 0.0
        for label in range(places.n_labels):
            counts = views.counts[views.labels == label]
            theta = (counts + alphas[label]) / (counts.sum(axis=1) + precision[label])[:, None]
            view_alphas = view_concentration(precision[label], ratio) * theta
            for v, x in enumerate(counts):
                scores = dcm_log_pmf_sparse(x, view_alphas)
                total += logsumexp(np.delete(scores, v)) - np.log(counts.shape[0] - 1)
        return total

    def new_frames(ratio):
        mixture = ViewMixture(views, alphas, view_concentration(precision, ratio))
        index = {name: k for k, name in enumerate(places.names)}
        return sum(mixture.log_likelihood(x)[index[label]]
                   for x, label in zip(histograms[1::2], labels[1::2], strict=True))

    ratio = views.ratio
    assert 1.0 <= ratio <= MAX_VIEW_RATIO and ratio > places.view_ratio
    best = left_out(ratio)
    for factor in (0.25, 0.5, 2.0):
        if ratio * factor >= 1.0:
            assert best > left_out(ratio * factor)
    assert new_frames(ratio) > new_frames(places.view_ratio)
    # No place exceeds max_frames, so no frame is drawn and the fit's ratio is found again.
    assert leave_one_out_view_ratio(views, alphas, rng=0) == ratio
    with pytest.raises(PlissInputError, match="max_frames"):
        leave_one_out_view_ratio(views, alphas, max_frames=0)


def test_a_drawn_subset_of_left_out_frames_is_scored(world):
    """Beyond ``max_frames`` a place's left-out frames are a draw of ``rng`` (the same draw
    for one seed), each still scored by all the place's other views."""
    histograms, labels = world
    places = fit_place_models(histograms, labels, keep_views=True, rng=0)
    views, alphas = places.views, places.alphas
    precision = alphas.sum(axis=1)
    draws = np.random.default_rng(5)
    drawn = [np.sort(draws.choice(40, 5, replace=False)) for _ in range(places.n_labels)]

    def left_out(ratio):
        total = 0.0
        for label, rows in enumerate(drawn):
            counts = views.counts[views.labels == label]
            theta = (counts + alphas[label]) / (counts.sum(axis=1) + precision[label])[:, None]
            view_alphas = view_concentration(precision[label], ratio) * theta
            for v in rows:
                scores = dcm_log_pmf_sparse(counts[v], view_alphas)
                total += logsumexp(np.delete(scores, v)) - np.log(counts.shape[0] - 1)
        return total

    ratio = leave_one_out_view_ratio(views, alphas, max_frames=5, rng=5)
    assert ratio == leave_one_out_view_ratio(views, alphas, max_frames=5, rng=5)
    assert ratio != leave_one_out_view_ratio(views, alphas, max_frames=5, rng=6)
    assert left_out(ratio) > max(left_out(ratio * 0.9), left_out(ratio / 0.9))


def test_with_groups_a_frame_is_scored_by_the_other_groups_views(world):
    """Given the recordings the frames come from, a frame is left out with its recording:
    the ratio maximises the likelihood of each frame under the other recordings' views;
    groups that never split a label leave the frames out one by one."""
    histograms, labels = world
    # The places take turns (runs of 20 frames out of label order) and every view's frames
    # lie in both recordings, so the views' order (label by label) is not the frames'.
    order = np.arange(len(labels)).reshape(8, 20)[[0, 2, 4, 6, 1, 3, 5, 7]].ravel()
    histograms, labels = histograms[order], labels[order]
    halves = (np.arange(len(labels)) // 10) % 2
    places = fit_place_models(histograms, labels, groups=halves, keep_views=True, rng=0)
    views, alphas = places.views, places.alphas
    grouped = halves[np.argsort(labels, kind="stable")]  # the views' order: label by label
    precision = alphas.sum(axis=1)

    def other_groups(ratio):
        total = 0.0
        for label in range(places.n_labels):
            rows = views.labels == label
            counts, group = views.counts[rows], grouped[rows]
            theta = (counts + alphas[label]) / (counts.sum(axis=1) + precision[label])[:, None]
            view_alphas = view_concentration(precision[label], ratio) * theta
            for x, g in zip(counts, group, strict=True):
                total += logsumexp(dcm_log_pmf_sparse(x, view_alphas[group != g]))
                total -= np.log(np.sum(group != g))
        return total

    ratio = views.ratio
    assert other_groups(ratio) > max(other_groups(ratio * 0.8), other_groups(ratio * 1.25))
    one_by_one = leave_one_out_view_ratio(views, alphas, rng=0)
    assert not np.isclose(ratio, one_by_one)
    by_label = np.array([int(name[-1]) for name in labels])  # a recording per place
    assert leave_one_out_view_ratio(views, alphas, by_label[np.argsort(labels, kind="stable")],
                                    rng=0) == one_by_one
    with pytest.raises(PlissInputError, match="groups: expected one per view"):
        leave_one_out_view_ratio(views, alphas, grouped[:-1])


def test_the_views_ratio_needs_a_place_of_two_views():
    views = TrainingViews(counts=np.ones((2, 4), np.int32), labels=np.array([0, 1]))
    assert leave_one_out_view_ratio(views, np.ones((2, 4))) is None


def test_a_mixture_needs_positive_view_precisions():
    """A view ratio below 1 / (s + 1) gives a place's views a precision <= 0."""
    views = TrainingViews(counts=np.ones((2, 4), np.int32), labels=np.array([0, 1]))
    with pytest.raises(PlissInputError, match="view_ratio"):
        ViewMixture(views, np.ones((2, 4)), np.array([5.0, -0.1]))
