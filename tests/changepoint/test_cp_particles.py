"""Particle filter against the exact posterior, and the resampling scheme's invariants."""

import numpy as np
import pytest

from pliss.changepoint import (
    ConstantHazard,
    DCMModel,
    ExactBOCPD,
    GaussianModel,
    ParticleBOCPD,
    segment,
)
from pliss.changepoint.resampling import fearnhead_clifford
from pliss.eval import f1_score


def figure2_series(rng, length=250):
    """Univariate Gaussian data in 4 segments of distinct means (cf. the paper's Figure 2)."""
    means = rng.permutation([-3.0, 0.0, 3.0, 6.0])
    data = np.concatenate([rng.normal(m, 1.0, length) for m in means])
    return data, [length, 2 * length, 3 * length]


def total_variations(exact, particles, data):
    tvs = []
    for row in data:
        exact.update(row)
        particles.update(row)
        p = np.zeros(exact.t + 1)
        q = np.zeros(exact.t + 1)
        p[exact.run_lengths] = np.exp(exact.log_probs)
        q[particles.run_lengths] = np.exp(particles.log_probs)
        tvs.append(0.5 * np.abs(p - q).sum())
    return np.array(tvs)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_particles_close_to_exact_on_gaussian(seed):
    # The exact posterior of a homogeneous segment spreads a few tenths of its mass thinly
    # over hundreds of older run lengths; 100 particles can only sample that tail, so the
    # per-step distance peaks there. It is small at 95% of the steps and on average.
    rng = np.random.default_rng(seed)
    data, truth = figure2_series(rng)
    exact = ExactBOCPD(GaussianModel(), ConstantHazard(250))
    particles = ParticleBOCPD(GaussianModel(), ConstantHazard(250), n_particles=100, rng=seed)
    tvs = total_variations(exact, particles, data[:, None])
    assert np.percentile(tvs, 95) < 0.05, np.percentile(tvs, 95)
    assert tvs.mean() < 0.01, tvs.mean()
    assert exact.changepoints().tolist() == particles.changepoints().tolist()
    np.testing.assert_allclose(exact.changepoints(), truth, atol=3)


@pytest.mark.parametrize("seed", [0, 1])
def test_particles_close_to_exact_on_dcm_stream(seed):
    rng = np.random.default_rng(seed)
    dim = 32
    alphas = [rng.gamma(0.5, 1.0, dim) * 2 + 0.05 for _ in range(3)]
    docs = []
    for alpha in [alphas[0], alphas[1], alphas[2], alphas[0]]:
        for _ in range(80):
            docs.append(rng.multinomial(200, rng.dirichlet(alpha)))
    data = np.array(docs)
    alpha0 = np.full(dim, 0.5)
    tvs = total_variations(ExactBOCPD(DCMModel(alpha0=alpha0), ConstantHazard(100)),
                           ParticleBOCPD(DCMModel(alpha0=alpha0), ConstantHazard(100),
                                         n_particles=100, rng=seed), data)
    assert tvs.max() < 0.05, tvs.max()


def test_particles_reproducible_under_a_seed():
    rng = np.random.default_rng(3)
    data, _ = figure2_series(rng)
    runs = [segment(data, GaussianModel(), method="particles", n_particles=20, rng=11)
            for _ in range(2)]
    np.testing.assert_array_equal(runs[0].cp_probability, runs[1].cp_probability)
    np.testing.assert_array_equal(runs[0].changepoints, runs[1].changepoints)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_f1_on_long_piecewise_gaussian_series(seed):
    rng = np.random.default_rng(seed)
    lengths = rng.integers(150, 400, 30)
    edges = np.cumsum(lengths)
    edges = edges[edges < 5000]
    bounds = np.r_[0, edges, 5000]
    means = np.cumsum(rng.choice([-1, 1], len(bounds) - 1) * rng.uniform(2, 4, len(bounds) - 1))
    data = np.concatenate([rng.normal(m, 1.0, b - a)
                           for m, a, b in zip(means, bounds[:-1], bounds[1:], strict=True)])
    result = segment(data, GaussianModel(), method="particles", n_particles=100, rng=seed)
    assert f1_score([edges.tolist()], result.changepoints, margin=5) >= 0.95


def test_fearnhead_clifford_invariants():
    rng = np.random.default_rng(0)
    weights = rng.dirichlet(np.full(50, 0.3))
    indices, new = fearnhead_clifford(weights, 20, rng)
    assert len(indices) == 20 and len(set(indices.tolist())) == 20
    assert new.sum() == pytest.approx(1.0)
    large = weights >= np.sort(weights)[-1]  # the heaviest is always kept with its weight
    assert np.flatnonzero(large)[0] in indices
    heaviest = np.argmax(weights)
    assert new[indices.tolist().index(heaviest)] == pytest.approx(weights[heaviest])


def test_fearnhead_clifford_is_unbiased():
    rng = np.random.default_rng(1)
    weights = rng.dirichlet(np.full(12, 0.5))
    mean = np.zeros(12)
    draws = 20000
    for _ in range(draws):
        indices, new = fearnhead_clifford(weights, 5, rng)
        mean[indices] += new
    np.testing.assert_allclose(mean / draws, weights, atol=0.01)
