"""The filters' copy-saving paths (``concat_take``, ``update_in_place``) give the results of
the five pure protocol methods, to the bit."""

import numpy as np
import pytest
from scipy.special import digamma, gammaln

from pliss.changepoint import ConstantHazard, DCMModel, ExactBOCPD, ParticleBOCPD
from pliss.changepoint.gamma_differences import digamma_difference, lgamma_difference
from pliss.changepoint.models.base import concat_take_fields, stack_fields_padded, take_fields
from pliss.places import PlaceLabeler, fit_place_models
from pliss.places.observation import PlaceObservationModel


class PureOnly:
    """A model seen through the five pure methods alone (no copy-saving paths)."""

    def __init__(self, model):
        self._model = model

    def __getattr__(self, name):
        if name in ("concat_take", "update_in_place"):
            raise AttributeError(name)
        return getattr(self._model, name)


def dcm_stream(rng, dim=64, segments=4, length=30, total=300):
    parts = []
    for _ in range(segments):
        alpha = rng.gamma(0.5, size=dim) * 4.0
        theta = rng.dirichlet(alpha, size=length)
        parts.append(np.array([rng.multinomial(total, p) for p in theta]))
    return np.vstack(parts)


def stacked_state(model: DCMModel, frames: np.ndarray) -> dict:
    """The statistics of every suffix of ``frames`` stacked, as an exact filter holds them."""
    state = model.prior_state()
    for x in frames:
        state = model.concat(model.prior_state(), model.update(state, x))
    return state


def assert_states_equal(first: dict, second: dict):
    assert first.keys() == second.keys()
    for key in first:
        assert first[key].shape == second[key].shape, key
        assert np.array_equal(first[key], second[key]), key


@pytest.mark.parametrize("make_filter", [
    lambda model: ParticleBOCPD(model, ConstantHazard(20.0), n_particles=12, rng=4),
    lambda model: ExactBOCPD(model, ConstantHazard(20.0), max_run_length=25),
    lambda model: ExactBOCPD(model, ConstantHazard(20.0), prune_threshold=1e-4),
])
def test_filters_give_the_pure_methods_results_to_the_bit(make_filter):
    data = dcm_stream(np.random.default_rng(0))
    # cap 4 puts counts in the tail registry, which grows during the run
    fast = make_filter(DCMModel(alpha0=np.full(64, 0.4), cap=4, prior_strength=3.0))
    pure = make_filter(PureOnly(DCMModel(alpha0=np.full(64, 0.4), cap=4, prior_strength=3.0)))
    for x in data:
        a, b = fast.update(x), pure.update(x)
        assert a == b
        assert np.array_equal(fast.run_lengths, pure.run_lengths)
        assert np.array_equal(fast.log_probs, pure.log_probs)
        assert_states_equal(fast.states, pure.states)
    assert np.array_equal(fast.changepoints(), pure.changepoints())
    assert fast.changepoints().size >= 2  # the stream's changes are found, not an empty run


def test_labeler_is_the_same_with_the_pure_methods():
    rng = np.random.default_rng(1)
    data = dcm_stream(rng, segments=5, length=40)
    labels = np.repeat([f"p{k}" for k in range(5)], 40)
    places = fit_place_models(data[::2], labels[::2], rng=0)
    runs = []
    for pure in (False, True):
        labeler = PlaceLabeler(places=places, n_particles=20, rng=0, model_choice=True,
                               likelihood_power=0.05)
        if pure:
            labeler.filter.model = PureOnly(labeler.filter.model)
        runs.append([labeler.update(x) for x in data])
    for a, b in zip(*runs, strict=True):
        assert a.label == b.label and a.map_run_length == b.map_run_length
        assert np.array_equal(a.distribution, b.distribution)
        assert np.array_equal(a.marginal, b.marginal)
    assert np.mean([r.label for r in runs[0]] == labels) > 0.9


def test_dcm_update_is_pure_and_update_in_place_equals_it():
    rng = np.random.default_rng(2)
    model = DCMModel(alpha0=np.full(32, 0.5), cap=3)
    state = stacked_state(model, rng.integers(0, 8, (6, 32)))
    x = rng.integers(0, 8, 32)
    expected = model.update(state, x)
    kept = {key: value.copy() for key, value in state.items()}
    assert_states_equal(model.update(state, x), expected)
    assert_states_equal(state, kept)  # update is pure
    gathered = model.concat_take(model.prior_state(), state, None)
    assert_states_equal(model.update_in_place(gathered, x),
                        model.update(model.concat(model.prior_state(), state), x))


@pytest.mark.parametrize("indices", [None, [0, 2, 3], [1, 2, 4], [0], [3, 4], [4, 0, 2], []])
def test_concat_take_equals_take_of_concat(indices):
    rng = np.random.default_rng(3)
    first = {"a": rng.normal(size=(2, 3)), "t": rng.normal(size=(2, 1)), "n": np.arange(2.0)}
    second = {"a": rng.normal(size=(3, 3)), "t": rng.normal(size=(3, 4)), "n": np.arange(3.0)}
    joined = stack_fields_padded(first, second, ("t",))
    assert joined["t"].shape == (5, 4) and np.all(joined["t"][:2, 1:] == 0)
    expected = joined if indices is None else take_fields(joined, np.array(indices, dtype=int))
    got = concat_take_fields(first, second, None if indices is None else np.array(indices, int),
                             padded=("t",))
    assert_states_equal(got, expected)


def test_place_model_concat_take_keeps_the_label_columns():
    rng = np.random.default_rng(4)
    alphas = rng.gamma(1.0, size=(3, 16)) + 0.1
    model = PlaceObservationModel(DCMModel(alpha0=np.full(16, 0.5)), alphas)
    model.set_frame(rng.integers(0, 5, 16))
    state = model.update(model.prior_state(), rng.integers(0, 5, 16))
    state = model.concat(model.prior_state(), state)
    expected = model.take(model.concat(model.prior_state(), state), np.array([0, 2]))
    assert_states_equal(model.concat_take(model.prior_state(), state, np.array([0, 2])),
                        expected)


@pytest.mark.parametrize("shape", [(), (5,), (4, 5), (5, 7), (1, 9), (2, 3, 4)])
@pytest.mark.parametrize("low", [0.01, 150.0])  # every element below, or above, the switch
def test_gamma_differences_of_one_branch_keep_shape_values_and_order(shape, low):
    rng = np.random.default_rng(5)
    a = rng.uniform(low, low + 90.0, shape)
    d = rng.uniform(0.0, 30.0, shape)
    lg, dg = lgamma_difference(a, d), digamma_difference(a, d)
    assert np.shape(lg) == shape and np.shape(dg) == shape
    assert np.allclose(lg, gammaln(a + d) - gammaln(a), rtol=1e-12, atol=1e-9)
    assert np.allclose(dg, digamma(a + d) - digamma(a), rtol=1e-12, atol=1e-12)
    # a transposed (Fortran-ordered) input gives a C-ordered result, as a mixed one does
    if np.ndim(a) == 2:
        assert lgamma_difference(a.T, d.T).flags["C_CONTIGUOUS"]


def test_dcm_update_refits_the_rows_it_would_refit_one_by_one():
    # Hypotheses of 1-40 frames with a refit window of 4: the young ones lead and the old
    # ones refit every few frames, so both of an update's row blocks are exercised.
    rng = np.random.default_rng(6)
    model = DCMModel(alpha0=np.full(24, 0.6), cap=3, refit_window=4)
    data = rng.integers(0, 9, (40, 24))
    rows = []
    for length in range(1, 41):
        state = model.prior_state()
        for x in data[40 - length:]:
            state = model.update(state, x)
        rows.append(state)
    state = rows[0]
    for row in rows[1:]:
        state = model.concat(state, row)
    refit = model.refit_rows(state["n_docs"] + 1)
    assert 4 < refit.size < 40 and refit[0] == 0 and np.any(np.diff(refit) > 1)
    x = rng.integers(0, 9, 24)
    batch = model.update(state, x)
    for i in range(40):
        one = model.update(model.take(state, np.array([i])), x)
        for key in ("alpha", "exceed", "n_docs"):
            assert np.array_equal(batch[key][i], one[key][0]), (key, i)
    moved = np.flatnonzero(np.any(batch["alpha"] != state["alpha"], axis=1))
    assert np.array_equal(moved, refit)


def reference_fixed_point(model: DCMModel, state: dict, alpha: np.ndarray) -> np.ndarray:
    """The regularised fixed-point step written out as before the copies were cut: a
    casting sum over the cap, and the prior's rates computed afresh."""
    j = np.arange(model.cap, dtype=np.float32)
    numerator = (state["exceed"] / (alpha.astype(np.float32)[:, :, None] + j)).sum(
        axis=2, dtype=np.float64)
    numerator += model._tail_sum(state["tail"], alpha, 0)
    values = np.asarray(model._total_values, dtype=float)
    mult = state["totals"]
    denominator = (mult * digamma_difference(alpha.sum(axis=1)[:, None], values[None, :])).sum(1)
    per_doc = (mult * digamma_difference(float(model.alpha0.sum()), values)[None, :]).sum(1)
    tau = model.prior_strength * per_doc / np.maximum(state["n_docs"], 1.0)
    scale = denominator + tau
    empty = scale <= 0
    new = (alpha * numerator + tau[:, None] * model.alpha0[None, :]) / np.where(
        empty, 1.0, scale)[:, None]
    return np.where(empty[:, None], alpha, new)


def test_fixed_point_equals_the_casting_sum_and_fresh_prior_rates_to_the_bit():
    # Frames of many totals (the registry of totals grows, so a stale cache of the prior's
    # rates would show) and counts past the cap (the tail), as a filter stacks them.
    rng = np.random.default_rng(7)
    model = DCMModel(alpha0=rng.gamma(0.5, size=48) + 0.01, cap=8, prior_strength=5.0)
    filt = ParticleBOCPD(model, ConstantHazard(15.0), n_particles=25, rng=1)
    for k in range(60):
        total = int(rng.integers(50, 900))
        filt.update(rng.multinomial(total, rng.dirichlet(np.full(48, 0.3 + k % 3))))
        state = filt.states
        assert np.array_equal(model._fixed_point(state, state["alpha"]),
                              reference_fixed_point(model, state, state["alpha"]))
    assert len(model._total_values) > 40 and len(model._tail_values) > 0


def test_the_gathered_states_inputs_are_left_as_they_were():
    rng = np.random.default_rng(8)
    model = DCMModel(alpha0=np.full(16, 0.5), cap=4)
    state = stacked_state(model, rng.integers(0, 9, (5, 16)))
    prior = model.prior_state()
    before = [{key: value.copy() for key, value in part.items()} for part in (prior, state)]
    model.update_in_place(model.concat_take(prior, state, np.array([0, 2, 4])),
                          rng.integers(0, 9, 16))
    for part, kept in zip((prior, state), before, strict=True):
        assert_states_equal(part, kept)


def test_an_unsupervised_labeler_is_the_same_with_the_pure_methods():
    # Places found, calibrated and learnt between steps (labels added and forgotten, the
    # prior refreshed): the copy-saving paths change none of it.
    data = dcm_stream(np.random.default_rng(9), segments=4, length=35)
    runs = []
    for pure in (False, True):
        labeler = PlaceLabeler(alpha0=np.full(64, 0.4), n_particles=20, rng=3,
                               calibration_replicates=40)
        if pure:
            labeler.filter.model = PureOnly(labeler.filter.model)
        runs.append([labeler.update(x) for x in data])
    assert len({r.label for r in runs[0]}) >= 2  # places were found
    for a, b in zip(*runs, strict=True):
        assert a.label == b.label and a.new_place == b.new_place
        assert np.array_equal(a.distribution, b.distribution)
        assert np.array_equal(a.marginal, b.marginal)


@pytest.mark.parametrize("low", [0.01, 150.0])
def test_gamma_differences_of_one_branch_equal_the_mixed_path_to_the_bit(low):
    rng = np.random.default_rng(10)
    a, d = rng.uniform(low, low + 90.0, 500), rng.uniform(0.0, 30.0, 500)
    other = 300.0 if low < 100 else 5.0  # one element of the other branch makes it mixed
    for f in (lgamma_difference, digamma_difference):
        assert np.array_equal(f(a, d), f(np.r_[a, other], np.r_[d, 1.0])[:-1])
