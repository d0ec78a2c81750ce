"""benchmarks/null_level.py: the novelty test's rejections of true visits of trained rooms."""

from __future__ import annotations

import types

import numpy as np

from pliss.places import make_place_stream, training_set


def _rates(module, view_concentration, null):
    stream = make_place_stream(n_known=3, n_unseen=0, dim=128, frame_total=300, n_visits=24,
                               dwell=(40, 60), precision=150.0,
                               view_concentration=view_concentration, rng=5)
    train_h, train_t = training_set(stream, per_place=120, view_concentration=view_concentration,
                                    rng=6)
    args = types.SimpleNamespace(seed=0, significance=0.01, replicates=300)
    # Training visits of one place follow each other: groups keep the view windows in one.
    visits = np.arange(len(train_h)) // 20
    places = module.calibrated(train_h, train_t, args, null, groups=visits)
    counts = module.visit_rejections(places, stream.histograms, stream.labels)
    assert set(counts) == {*module.TEST_LENGTHS, module.IN_A_ROW}
    assert all(tested == 24 for *_, tested in counts.values())
    # Every model rejecting is rarer than the own model rejecting.
    assert all(every <= own for own, every, _ in counts.values())
    return sum(r for r, _, _ in counts.values()) / sum(t for *_, t in counts.values())


def test_visits_drawn_from_the_models_are_rejected_at_about_the_significance(null_level):
    assert _rates(null_level, None, "independent frames") <= 0.04


def test_visits_sharing_a_view_are_rejected_unless_the_null_shares_it(null_level):
    """Independent frames' thresholds reject nearly every visit; the shared-view null about
    8 % of the tests (above the 1 % it is calibrated for: each model's precision and view
    ratio are themselves estimated from six training visits)."""
    assert _rates(null_level, 1500.0, "independent frames") > 0.9
    assert _rates(null_level, 1500.0, "shared views") <= 0.12


def test_the_heldout_level_learns_the_shared_views_from_the_training_visits(null_level):
    """Thresholds of independent frames set at the level of held-out training visits reject
    visits sharing a view about as rarely as visits drawn from the models (3 % and 2 % of
    the tests)."""
    assert _rates(null_level, 1500.0, "held-out level") <= 0.06
    assert _rates(null_level, None, "held-out level") <= 0.04
