"""PLISS online on synthetic streams: change points, labels, new places, unsupervised mode."""

import numpy as np
import pytest

from pliss.eval import f1_score, hungarian_matching
from pliss.places import PlaceLabeler, learn_prior


def run(labeler, histograms):
    return [labeler.update(h) for h in histograms]


def unseen_entries(stream):
    names = stream.labels
    starts = np.r_[0, stream.changepoints]
    return [(int(s), names[s]) for s in starts if names[s].startswith("unseen")]


def test_supervised_changepoints_labels_and_new_places(world):
    stream, places, _ = world
    labeler = PlaceLabeler(places=places, n_particles=100, calibration_replicates=150, rng=0)
    results = run(labeler, stream.histograms)
    assert f1_score([stream.changepoints.tolist()], labeler.changepoints(), margin=20) >= 0.95
    predicted = np.array([r.label for r in results])
    known = np.char.startswith(stream.labels, "place-")
    assert np.mean(predicted[known] == stream.labels[known]) >= 0.95
    # Every unseen place is labeled new within 10 frames of entering it.
    for start, name in unseen_entries(stream):
        window = predicted[start: start + 11]
        assert any(p.startswith("new-") for p in window), (name, start, window)
        created = [r.frame for r in results[start: start + 11] if r.new_place]
        assert created and created[0] - start <= 10
    # Each unseen place maps onto one discovered label.
    unseen = ~known
    matching = hungarian_matching(stream.labels[unseen], predicted[unseen])
    assert matching.accuracy >= 0.9


def test_outputs_are_distributions(world):
    stream, places, _ = world
    labeler = PlaceLabeler(places=places, n_particles=50, rng=1)
    for result in run(labeler, stream.histograms[:200]):
        assert result.distribution.sum() == pytest.approx(1.0)
        assert result.marginal.sum() == pytest.approx(1.0)
        assert 0.0 <= result.cp_probability <= 1.0
        assert result.label == result.label_names[int(np.argmax(result.distribution))]


def test_unsupervised_discovers_and_recognises_revisits(world):
    stream, _, _ = world
    rng = np.random.default_rng(3)
    sample = rng.choice(len(stream.histograms), 500, replace=False)
    labeler = PlaceLabeler(alpha0=learn_prior(stream.histograms[np.sort(sample)]),
                           n_particles=100, calibration_replicates=150, rng=4)
    predicted = np.array([r.label for r in run(labeler, stream.histograms)])
    matching = hungarian_matching(stream.labels, predicted)
    assert matching.accuracy >= 0.9
    # Revisits reuse labels: fewer labels than visits.
    assert len(set(predicted)) < len(stream.changepoints) + 1


def test_blank_frames_do_not_break_the_filter(world):
    stream, places, _ = world
    histograms = stream.histograms[:120].copy()
    histograms[40:45] = 0  # a blank wall: no features at all
    labeler = PlaceLabeler(places=places, n_particles=50, rng=2)
    results = run(labeler, histograms)
    assert all(np.isfinite(r.p_label) and np.isfinite(r.cp_probability) for r in results)
    first = stream.labels[0]
    assert np.mean([r.label == first for r in results[:40]]) > 0.9


def test_same_seed_same_run(world):
    stream, places, _ = world
    a = [r.to_record() for r in run(PlaceLabeler(places=places, n_particles=30, rng=5),
                                    stream.histograms[:150])]
    b = [r.to_record() for r in run(PlaceLabeler(places=places, n_particles=30, rng=5),
                                    stream.histograms[:150])]
    assert a == b
