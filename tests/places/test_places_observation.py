"""The observation model: label distributions in the state, and the choice among segment models."""

import numpy as np
import pytest

from pliss.changepoint import DCMModel
from pliss.changepoint.polya import dcm_log_pmf_sparse
from pliss.places.observation import PlaceObservationModel
from pliss.places.synthetic import sample_histograms

DIM = 64


@pytest.fixture
def places_and_frames():
    rng = np.random.default_rng(5)
    alphas = rng.gamma(2.0, 1.0, size=(3, DIM)) * 5.0
    frames = np.vstack([sample_histograms(alphas[k], 4, 300, rng) for k in (0, 0, 2)])
    return alphas, frames


def absorb(model, frames):
    """States and predictives of one segment fed ``frames``, in order."""
    state, predictives = model.prior_state(), []
    for x in frames:
        model.set_frame(x)
        predictives.append(float(model.log_predictive(state, x)[0]))
        state = model.update(state, x)
    return state, np.array(predictives)


def test_default_predicts_by_the_segment_model(places_and_frames):
    alphas, frames = places_and_frames
    segments = DCMModel(alpha0=np.ones(DIM), prior_strength=5.0)
    model = PlaceObservationModel(segments, alphas)
    state, predictives = absorb(model, frames)
    dcm_state, expected = segments.prior_state(), []
    for x in frames:
        expected.append(float(segments.log_predictive(dcm_state, x)[0]))
        dcm_state = segments.update(dcm_state, x)
    np.testing.assert_allclose(predictives, expected)
    # eq. 7: the label distribution is the normalised product of the frames' likelihoods.
    total = sum(dcm_log_pmf_sparse(x, alphas) for x in frames)
    np.testing.assert_allclose(state["labels"][0], total - np.logaddexp.reduce(total))


@pytest.mark.parametrize("power", [1.0, 0.2])
def test_model_choice_predicts_by_the_posterior_mixture(places_and_frames, power):
    alphas, frames = places_and_frames
    segments = DCMModel(alpha0=np.ones(DIM), prior_strength=5.0)
    model = PlaceObservationModel(segments, alphas, model_choice=True, likelihood_power=power)
    state, predictives = absorb(model, frames)
    # The reference: every segment model (three places, the segment's own DCM) a priori 1/4,
    # each weighted by its tempered likelihood of the frames so far.
    log_weights = np.full(4, -np.log(4.0))
    dcm_state, expected = segments.prior_state(), []
    for x in frames:
        component = power * np.append(dcm_log_pmf_sparse(x, alphas),
                                      segments.log_predictive(dcm_state, x)[0])
        posterior = log_weights - np.logaddexp.reduce(log_weights)
        expected.append(np.logaddexp.reduce(posterior + component))
        log_weights = log_weights + component
        dcm_state = segments.update(dcm_state, x)
    np.testing.assert_allclose(predictives, expected, rtol=1e-9)
    # The label distribution stays eq. 7's, untempered.
    places = log_weights[:3] / power
    np.testing.assert_allclose(state["labels"][0], places - np.logaddexp.reduce(places),
                               rtol=1e-9)
    own_odds = log_weights[3] - np.logaddexp.reduce(log_weights[:3])
    np.testing.assert_allclose(state["own"][0], own_odds, rtol=1e-9)


def test_model_choice_follows_hypotheses_through_concat_and_take(places_and_frames):
    alphas, frames = places_and_frames
    model = PlaceObservationModel(DCMModel(alpha0=np.ones(DIM), prior_strength=5.0), alphas,
                                  model_choice=True, likelihood_power=0.5)
    long, _ = absorb(model, frames)
    short, _ = absorb(model, frames[-2:])
    both = model.concat(short, long)
    model.set_frame(frames[0])
    together = model.log_predictive(both, frames[0])
    alone = [model.log_predictive(s, frames[0])[0] for s in (short, long)]
    np.testing.assert_allclose(together, alone)
    taken = model.take(both, np.array([1]))
    np.testing.assert_array_equal(taken["own"], long["own"])
    np.testing.assert_array_equal(taken["labels"], long["labels"])


def test_without_places_model_choice_is_the_segment_model(places_and_frames):
    _, frames = places_and_frames
    segments = DCMModel(alpha0=np.ones(DIM), prior_strength=5.0)
    plain = PlaceObservationModel(segments, np.zeros((0, DIM)))
    chosen = PlaceObservationModel(segments, np.zeros((0, DIM)), model_choice=True,
                                   likelihood_power=0.1)
    np.testing.assert_allclose(absorb(chosen, frames)[1], absorb(plain, frames)[1])
