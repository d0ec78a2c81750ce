"""benchmarks/losses.py: its segment readings and the partition of PLISS's errors."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest

from pliss.io import Sequence
from pliss.places import make_place_stream, training_set
from simworld.generate import generate_home
from simworld.render.materials import signature
from simworld.sequence_writer import write_sequence
from simworld.trajectory import make_trajectory


def test_visits_and_segment_labels(losses):
    truth = np.array(["a", "a", "b", "b", "b", "a"])
    np.testing.assert_array_equal(losses.visits(truth), [0, 0, 1, 1, 1, 2])
    # Two labels; the second frame of segment 0 outweighs the first.
    loglik = np.array([[0.0, -1.0], [-5.0, 0.0], [0.0, -2.0], [-1.0, 0.0], [-3.0, 0.0]])
    segments = np.array([0, 0, 1, 1, 1])
    np.testing.assert_array_equal(losses.segment_labels(loglik, segments, causal=True),
                                  [0, 1, 0, 0, 1])
    np.testing.assert_array_equal(losses.segment_labels(loglik, segments, causal=False),
                                  [1, 1, 1, 1, 1])


def test_one_test_partitions_the_errors(losses):
    stream = make_place_stream(n_known=3, n_unseen=1, dim=64, frame_total=200, n_visits=6,
                               dwell=(30, 50), precision=200.0, rng=3)
    train_h, train_t = training_set(stream, per_place=40, rng=4)
    args = types.SimpleNamespace(particles=20, replicates=30, significance=0.01, seed=0,
                                 shared_views=False, heldout_null=False, model_choice=False,
                                 likelihood_power=1.0, learn_revisits=None,
                                 found_place_prior=None, views=False, prior_strength=50.0,
                                 test_prior_strength=None)
    rooms = np.array([f"visit-{v}" for v in losses.visits(stream.labels)])
    looks = np.arange(len(stream.labels)) % 3
    counts = losses.one_test(train_h, train_t, stream.histograms, stream.labels, rooms, args,
                             test_looks=looks)
    trained = np.isin(stream.labels, np.unique(train_t))
    # Split by the rooms' signature surfaces, the counts add up to the whole.
    for row in ("trained frames", *losses.ROWS):
        assert sum(counts[row, s] for s in range(3)) == counts[row], row
    assert counts["trained frames", 1] == (trained & (looks == 1)).sum()
    assert counts["trained frames"] == trained.sum()
    assert counts["untrained frames"] == (~trained).sum() > 0
    assert (counts["PLISS online"] + counts["trained frames labeled new"]
            + counts["trained frames labeled another trained place"]) == counts["trained frames"]
    assert 0 <= counts["created spanning two visits"] <= counts["new places created"]
    assert counts["untrained frames labeled new"] > 0  # the unseen place is found
    assert 0 < counts["untrained frames labeled new, read by segments"] <= counts[
        "untrained frames"]
    # Well separated places: the true visits and PLISS both label nearly every frame right.
    for row in losses.ROWS:
        assert counts[row] >= 0.9 * counts["trained frames"], row


def test_one_room_untrained_leaves_the_largest_room_out(losses):
    stream = make_place_stream(n_known=3, n_unseen=0, dim=64, frame_total=200, n_visits=5,
                               dwell=(30, 50), precision=200.0, rng=5)
    args = types.SimpleNamespace(particles=20, replicates=30, significance=0.01, seed=0,
                                 shared_views=True, heldout_null=False, model_choice=False,
                                 likelihood_power=1.0, learn_revisits=None,
                                 found_place_prior=None, views=False, prior_strength=50.0,
                                 test_prior_strength=None)
    labels = stream.labels.astype(str)
    counts = losses.recognition_one_untrained([(stream.histograms, labels, labels)], args)
    names, frames = np.unique(labels, return_counts=True)
    tested = np.ones(len(labels), dtype=bool)
    tested[::3] = False
    largest = labels[tested] == names[np.argmax(frames)]
    assert counts["untrained frames"] == largest.sum() > 0
    assert counts["trained frames"] == (~largest).sum()
    assert 0 < counts["untrained frames labeled new"] <= counts["untrained frames"]


def test_signature_surfaces_counts_each_frames_room(losses, tmp_path):
    home = generate_home(3, rng=1)
    write_sequence(home, make_trajectory(home, None, rng=1), tmp_path / "seq", rng=1)
    with pytest.raises(SystemExit, match="no render block"):
        losses.signature_surfaces(tmp_path / "seq")
    meta_path = tmp_path / "seq" / "sequence.json"
    meta = json.loads(meta_path.read_text())
    # Room k keeps its signature on k of its two surfaces (families that are no signature
    # of that surface elsewhere).
    meta["render"] = {"preset": "easy", "materials": [
        {"room_id": room.id,
         "wall": signature(room.category, "wall") if room.id >= 1 else "beige_carpet",
         "floor": signature(room.category, "floor") if room.id >= 2 else "brick",
         "ceiling": "white_ceiling"} for room in home.rooms]}
    meta_path.write_text(json.dumps(meta))
    room_ids = Sequence(tmp_path / "seq").room_ids
    assert len(set(room_ids)) == 3
    np.testing.assert_array_equal(losses.signature_surfaces(tmp_path / "seq"),
                                  np.minimum(room_ids, 2))
    meta["render"]["materials"].pop()  # a block of another home
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(SystemExit, match=r"rooms \[0, 1\] are not those of rooms.geojson"):
        losses.signature_surfaces(tmp_path / "seq")
