"""PLISS online on synthetic streams: change points, labels, new places, unsupervised mode."""

from dataclasses import replace

import numpy as np
import pytest

import pliss.places.labeler as labeler_module
from pliss.errors import PlissInputError
from pliss.eval import f1_score, hungarian_matching
from pliss.io.run import RunWriter, read_run
from pliss.places import PlaceLabeler, learn_prior
from pliss.places.novelty import calibrate_places
from pliss.places.synthetic import sample_histograms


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
    # On the frame a place is found its segment starts over from the labels' prior: the new
    # label new_label_prior (0.75), the rest shared evenly.
    for result in (r for r in results if r.new_place):
        n_old = len(result.label_names) - 1
        np.testing.assert_allclose(result.distribution, [0.25 / n_old] * n_old + [0.75])
    assert any(r.new_place for r in results)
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
    # After the blank frames the filter still labels and still finds the next change.
    truth = stream.labels[:120]
    after = np.array([r.label for r in results[45:]])
    assert np.mean(after == truth[45:]) >= 0.95  # measured 100 %
    change = int(np.flatnonzero(truth[45:][1:] != truth[45:][:-1])[0]) + 46
    assert results[change + 10].map_run_length <= 10


def test_empty_frames_between_the_frames_change_no_novelty_decision(world):
    """A frame without features (a dark or blurred frame of keypoint words) says nothing about
    the place: the novelty test counts a segment's frames without them, so a stream with an
    empty frame after each of its frames finds the places the stream without them finds.
    (Counted in the filter's run length, the empty frames had trained places rejected at twice
    their segment's length, and discovered places' tests weakened.)"""
    stream, places, _ = world
    known = np.flatnonzero(np.char.startswith(stream.labels, "place-"))[:400]
    frames = stream.histograms[known]
    gaps = np.zeros((2 * len(frames), frames.shape[1]), dtype=frames.dtype)
    gaps[::2] = frames
    for made in (lambda: PlaceLabeler(places=places, n_particles=50,
                                      calibration_replicates=100, rng=2),
                 lambda: PlaceLabeler(alpha0=learn_prior(frames), n_particles=50,
                                      calibration_replicates=100, rng=2)):
        plain = run(made(), frames)
        gapped = run(made(), gaps)[::2]
        found = [np.array([r.frame // step for r in results if r.new_place], dtype=int)
                 for results, step in ((plain, 1), (gapped, 2))]
        # As many places, found within a few frames (the filters' draws differ over twice the
        # steps); the empty frames' bug made four false places here, or found one for three.
        assert found[0].shape == found[1].shape
        assert np.abs(found[0] - found[1]).max(initial=0) <= 6
        labels = [np.array([r.label for r in results]) for results in (plain, gapped)]
        assert np.mean(labels[0] == labels[1]) >= 0.95
    assert not any(r.new_place for r in run(PlaceLabeler(places=places, rng=0),
                                            np.zeros((40, frames.shape[1]), dtype=int)))


def test_same_seed_same_run(world):
    stream, places, _ = world
    a = [r.to_record() for r in run(PlaceLabeler(places=places, n_particles=30, rng=5),
                                    stream.histograms[:150])]
    b = [r.to_record() for r in run(PlaceLabeler(places=places, n_particles=30, rng=5),
                                    stream.histograms[:150])]
    assert a == b


def test_places_not_kept_are_reported_forgotten_when_their_segment_ends(world, tmp_path):
    stream, places, _ = world
    labeler = PlaceLabeler(places=places, n_particles=100, calibration_replicates=150,
                           keep_new_places=False, rng=0)
    results = run(labeler, stream.histograms)
    created = {r.label: r.frame for r in results if r.new_place}
    dropped = {name: r.frame for r in results for name in r.forgotten}
    assert len(created) >= len(unseen_entries(stream))
    # Every discovered place is dropped once its segment has ended, and never output again.
    assert set(dropped) == set(created) - set(results[-1].label_names)
    alive = [name for name in results[-1].label_names if name.startswith("new-")]
    assert len(alive) <= 1  # at most the place of the segment still going on
    for name, frame in dropped.items():
        assert frame > created[name]
        assert all(r.label != name and name not in r.label_names for r in results[frame:])
    # The RUN keeps the events.
    with RunWriter(tmp_path / "run", label_names=list(places.names)) as writer:
        for r in results:
            for name in r.label_names:
                if name not in writer.label_names:
                    writer.add_label(name)
            writer.write(r.to_record())
    assert read_run(tmp_path / "run").forgotten == dropped


def test_a_segment_run_past_a_change_into_a_known_place_makes_no_new_place(world):
    """A new place needs the segment's last frames rejected on their own as well: frames of a
    known place after a few of another are a mixture no model explains, not a new place."""
    stream, places, _ = world
    rng = np.random.default_rng(8)

    def recent_rejected(*sources):
        labeler = PlaceLabeler(places=places, n_particles=20, calibration_replicates=100, rng=0)
        for name, n in sources:
            labeler._recent.extend(sample_histograms(stream.alphas[name], n, 400, rng))
        return labeler._recent_frames_rejected(16)

    window = PlaceLabeler(places=places, rng=0).min_segment
    assert not recent_rejected(("place-0", window))
    assert not recent_rejected(("unseen-0", 3), ("place-1", window))  # the window holds the last
    assert recent_rejected(("unseen-0", window))
    assert recent_rejected(("place-1", 3), ("unseen-1", window))
    # A segment no longer than the window was tested whole already: even frames of a known
    # place pass this check (the whole segment's test decided).
    labeler = PlaceLabeler(places=places, rng=0)
    labeler._recent.extend(sample_histograms(stream.alphas["place-0"], window, 400, rng))
    assert labeler._recent_frames_rejected(window)


def test_few_new_places_when_known_places_follow_each_other(world):
    """Known places in turn, each entered without a pause: the filter notices each change a
    few frames late, and those mixed segments make no new place (without the recent-frames
    check these three tours create 4)."""
    stream, places, _ = world
    created = 0
    for seed in (9, 10, 11):
        rng = np.random.default_rng(seed)
        frames = np.vstack([sample_histograms(stream.alphas[f"place-{k % 5}"], 25, 400, rng)
                            for k in range(12)])
        results = run(PlaceLabeler(places=places, n_particles=50, calibration_replicates=100,
                                   rng=1), frames)
        created += sum(r.new_place for r in results)
    assert created <= 1


def test_shared_views_calibrate_with_the_models_view_ratio(world):
    """With ``shared_views``, known, discovered and default calibrations draw segments sharing
    a view of each model's precision times the models' view ratio (higher thresholds than
    independent frames give); by default, and unsupervised, frames are independent."""
    _, places, _ = world
    bare = replace(places, thresholds=None, view_ratio=5.0)
    shared = PlaceLabeler(places=bare, shared_views=True, calibration_replicates=300, rng=0)
    independent = PlaceLabeler(places=bare, calibration_replicates=300, rng=0)
    assert shared.view_ratio == 5.0 and independent.view_ratio is None
    for make in (lambda lab: lab._calibration(0), lambda lab: lab._default_calibration()):
        assert np.all(make(shared).thresholds[1:] > make(independent).thresholds[1:])
    with pytest.raises(PlissInputError, match=r"shared_views \(--shared-views\): .*unsupervised"):
        PlaceLabeler(alpha0=places.alpha0, shared_views=True, rng=0)
    with pytest.raises(PlissInputError, match=r"shared_views \(--shared-views\): .*train again"):
        PlaceLabeler(places=replace(places, view_ratio=None), shared_views=True, rng=0)
    # Thresholds stored for one null are not used for the other.
    assert places.threshold_view_ratio is None
    assert all(c is not None for c in PlaceLabeler(places=places, rng=0)._calibrations)
    assert all(c is None for c in PlaceLabeler(places=places, shared_views=True,
                                               rng=0)._calibrations)
    stored = calibrate_places(bare, replicates=50, shared_views=True, rng=0)
    assert stored.threshold_view_ratio == 5.0
    assert all(c is not None for c in PlaceLabeler(places=stored, shared_views=True,
                                                   rng=0)._calibrations)
    assert all(c is None for c in PlaceLabeler(places=stored, rng=0)._calibrations)


def test_a_discovered_place_is_calibrated_as_it_was_fitted(world, monkeypatch):
    """Unsupervised, a place the run finds is tested against re-fits as regularised as its
    own fit, to as many frames of one view, and with the stream's view ratio the prior's null
    and the found places' share views."""
    stream, places, _ = world
    calls = []
    original = labeler_module.calibrate
    monkeypatch.setattr(labeler_module, "calibrate",
                        lambda *a, **k: calls.append(k) or original(*a, **k))
    alpha0 = learn_prior(stream.histograms[::4])
    labeler = PlaceLabeler(alpha0=alpha0, view_ratio=2.0, n_particles=30,
                           calibration_replicates=30, rng=0)
    for h in stream.histograms[:600]:
        labeler.update(h)
    found = [k for k in calls if k["training_frames"] is not None]
    prior = [k for k in calls if k["training_frames"] is None]
    assert found and prior
    assert all(k["training_visits"] >= 1 and k["refit_prior"][1] > 0
               and k["view_concentration"] is not None for k in found)
    assert any(k["training_visits"] == 1 for k in found)  # first calibrated on its segment
    assert all(k["refit_prior"] is None and k["view_concentration"] is not None for k in prior)
    # Supervised, the places found keep the laxer null of maximum-likelihood re-fits.
    calls.clear()
    supervised = PlaceLabeler(places=places, n_particles=30, calibration_replicates=30, rng=0)
    first_unseen = int(np.flatnonzero(np.char.startswith(stream.labels, "unseen"))[0])
    for h in stream.histograms[first_unseen:first_unseen + 400]:
        supervised.update(h)
    found = [k for k in calls if k["training_visits"] == 1]
    assert found and all(k["refit_prior"] is None and k["view_concentration"] is None
                         for k in found)
    # Unsupervised without a view ratio, the re-fits stay maximum-likelihood too.
    calls.clear()
    independent = PlaceLabeler(alpha0=alpha0, n_particles=30, calibration_replicates=30, rng=0)
    for h in stream.histograms[:600]:
        independent.update(h)
    found = [k for k in calls if k["training_frames"] is not None]
    assert found and all(k["refit_prior"] is None and k["view_concentration"] is None
                         for k in found)
    with pytest.raises(PlissInputError, match="view_ratio: trained places carry their own"):
        PlaceLabeler(places=places, view_ratio=2.0, rng=0)
    with pytest.raises(PlissInputError, match="view_ratio"):
        PlaceLabeler(alpha0=alpha0, view_ratio=-1.0, rng=0)


def test_a_pickled_labeler_resumes_as_the_one_that_went_on(world):
    """A checkpoint between frames (pickle or deepcopy) goes on exactly as the original, and
    the models' arrays the caller keeps can change without changing a running labeler."""
    import copy
    import pickle

    stream, places, _ = world
    frames = stream.histograms[:160]
    for made in (lambda: PlaceLabeler(places=places, n_particles=40, rng=6),
                 lambda: PlaceLabeler(alpha0=learn_prior(frames), n_particles=None,
                                      calibration_replicates=60, rng=6)):
        labeler = made()
        run(labeler, frames[:90])
        checkpoints = [pickle.loads(pickle.dumps(labeler)), copy.deepcopy(labeler)]
        rest = run(labeler, frames[90:])
        for resumed in checkpoints:
            again = run(resumed, frames[90:])
            assert [r.label for r in again] == [r.label for r in rest]
            for a, b in zip(again, rest, strict=True):
                np.testing.assert_array_equal(a.distribution, b.distribution)
                assert a.cp_probability == b.cp_probability
            np.testing.assert_array_equal(resumed.changepoints(), labeler.changepoints())
    mine = replace(places, alphas=places.alphas.copy(), alpha0=places.alpha0.copy(),
                   thresholds=places.thresholds.copy())
    first, untouched = PlaceLabeler(places=mine, rng=7), PlaceLabeler(places=places, rng=7)
    run(first, frames[:40])
    run(untouched, frames[:40])
    stored = first._calibration(0).thresholds.copy()
    mine.alphas[:] *= 3.0  # the caller reuses its models for something else
    mine.alpha0[:] *= 3.0
    mine.thresholds[:] = -1e9
    np.testing.assert_array_equal(first._calibration(0).thresholds, stored)
    for a, b in zip(run(first, frames[40:]), run(untouched, frames[40:]), strict=True):
        np.testing.assert_array_equal(a.distribution, b.distribution)
