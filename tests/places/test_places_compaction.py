"""The DCM's registry of large counts is compacted on long streams, changing no result."""

import numpy as np
import pytest

import pliss.changepoint.models.dcm as dcm
from pliss.changepoint import ConstantHazard, DCMModel, ParticleBOCPD, segment
from pliss.errors import PlissInputError
from pliss.places import (
    PlaceLabeler,
    fit_place_models,
    learn_prior,
    make_place_stream,
    training_set,
)
from pliss.places.bootstrap import simulate_dcm
from pliss.places.learning import compact_segments
from pliss.places.novelty import calibrate_places


def test_compaction_forgets_the_pairs_no_state_holds_and_keeps_every_statistic():
    model = DCMModel(alpha0=np.full(4, 0.5), cap=4)
    state = model.prior_state()
    for x in ([9, 0, 5, 0], [0, 7, 0, 1], [6, 0, 0, 0]):
        state = model.update(state, np.array(x))
    # Three hypotheses: the first frame's pairs only in the oldest, none left in the others.
    old, young = model.take(state, [0]), model.update(model.prior_state(), np.array([0, 8, 0, 0]))
    before = [model.statistics(s, 0) for s in (old, young)]
    assert len(model._tail_values) == 5  # (0, 9), (2, 5), (1, 7), (0, 6), (1, 8)
    compacted = model.compact([young])  # the oldest is given up
    assert model._tail_values == [8] and compacted[0]["tail"].tolist() == [[1.0]]
    assert model.statistics(compacted[0], 0).tail == before[1].tail
    assert model.statistics(compacted[0], 0).totals == before[1].totals
    # New pairs register after the kept ones; a kept one is found again.
    later = model.update(compacted[0], np.array([0, 8, 0, 9]))
    assert model._tail_values == [8, 9] and later["tail"].tolist() == [[2.0, 1.0]]
    assert model.compaction_due() is False


def stream_of_large_counts():
    # 2,000 counts over 256 words: most words of a frame hold more than the cap's 16.
    return make_place_stream(n_known=3, n_unseen=1, dim=256, frame_total=2000, n_visits=7,
                             dwell=(40, 70), precision=300.0, rng=5)


@pytest.mark.parametrize("supervised", [True, False], ids=["supervised", "unsupervised"])
def test_a_labeler_compacting_often_labels_as_one_that_never_does(monkeypatch, supervised):
    stream = stream_of_large_counts()
    if supervised:
        histograms, labels = training_set(stream, per_place=40, rng=1)
        places = calibrate_places(fit_place_models(histograms, labels, rng=2), replicates=60,
                                  rng=3)
        options = {"places": places}
    else:
        options = {"alpha0": learn_prior(stream.histograms[::4])}
    runs, compactions = {}, []
    compact = DCMModel.compact
    monkeypatch.setattr(DCMModel, "compact",
                        lambda self, states: compactions.append(len(states)) or compact(self,
                                                                                    states))
    for width in (10**9, 64):  # never, and every time the registry doubles past 64 pairs
        monkeypatch.setattr(dcm, "COMPACT_WIDTH", width)
        labeler = PlaceLabeler(n_particles=40, calibration_replicates=60, rng=4, **options)
        results = [labeler.update(x) for x in stream.histograms]
        runs[width] = (results, labeler.changepoints(), len(labeler.segments._tail_values))
        assert (len(compactions) > 2) is (width == 64)
    (plain, plain_cps, plain_width), (compact, compact_cps, compact_width) = runs.values()
    assert [r.label for r in compact] == [r.label for r in plain]
    assert [r.new_place for r in compact] == [r.new_place for r in plain]
    np.testing.assert_array_equal(compact_cps, plain_cps)
    for a, b in zip(compact, plain, strict=True):
        np.testing.assert_allclose(a.distribution, b.distribution, rtol=1e-9, atol=1e-12)
        assert a.cp_probability == pytest.approx(b.cp_probability, rel=1e-9, abs=1e-12)
    assert compact_width < plain_width
    if not supervised:  # the trails' rows (revisits learnt) are compacted with the states
        assert max(compactions) > 1


def test_compacting_keeps_the_statistics_of_every_hypothesis_and_trail_row():
    stream = stream_of_large_counts()
    labeler = PlaceLabeler(alpha0=learn_prior(stream.histograms[::4]), n_particles=30,
                           calibration_replicates=40, rng=2)
    for x in stream.histograms[:150]:
        labeler.update(x)
    segments, trails = labeler.segments, [labeler._segment, labeler._discovery]

    def everything():
        states = labeler.filter.states
        held = [(states, k) for k in range(len(labeler.filter.run_lengths))]
        held += [(row, 0) for trail in trails for row in trail.rows()]
        return [(s.tail, s.totals, s.n_docs) for s in
                (segments.statistics(state, k) for state, k in held)]

    before, width = everything(), len(segments._tail_values)
    assert len(before) > 30  # the trails hold rows too
    compact_segments(segments, labeler.filter, trails)
    assert everything() == before and len(segments._tail_values) < width
    assert labeler.filter._prior["tail"].shape[1] == len(segments._tail_values)


def test_segment_compacts_a_dcm_series_and_finds_the_same_changes(monkeypatch):
    from pliss.changepoint import segment

    stream = stream_of_large_counts()
    data = stream.histograms[:200]
    runs = []
    for width in (10**9, 64):
        monkeypatch.setattr(dcm, "COMPACT_WIDTH", width)
        model = DCMModel(alpha0=learn_prior(data[::4]), prior_strength=50.0)
        runs.append((segment(data, model, method="particles", n_particles=30, rng=1),
                     len(model._tail_values)))
    (plain, plain_width), (compact, compact_width) = runs
    np.testing.assert_array_equal(compact.changepoints, plain.changepoints)
    np.testing.assert_allclose(compact.cp_probability, plain.cp_probability, rtol=1e-9,
                               atol=1e-12)
    assert compact_width < plain_width


def test_a_filter_whose_model_another_filter_compacted_refuses_its_next_sample():
    """Sharing one DCMModel is exact until one filter compacts it: the other's states then
    read other pairs in their columns (a broadcast error, or silently wrong numbers)."""
    rng = np.random.default_rng(0)
    frames = np.vstack([simulate_dcm(rng.gamma(0.3, 1.0, 64) + 0.01, 500, 2000, rng)
                        for _ in range(6)])
    model = DCMModel(alpha0=np.ones(64))
    first = ParticleBOCPD(model, ConstantHazard(100.0), n_particles=30, rng=2)
    waiting = ParticleBOCPD(model, ConstantHazard(100.0), n_particles=30, rng=2)
    for x in frames[:100]:
        first.update(x)
    segment(frames[100:], model, method="particles", rng=1)  # compacts the shared model
    assert model.generation > 0
    with pytest.raises(PlissInputError, match="was compacted by another filter"):
        first.update(frames[100])
    assert first.t == 99  # refused before anything changed
    assert np.isfinite(waiting.update(frames[0]).cp_probability)  # nothing absorbed yet: fine
