"""Oracle tests: the online filters against brute-force enumeration of every segmentation."""

import itertools

import numpy as np
import pytest
from scipy.special import gammaln, logsumexp

from pliss.changepoint import (
    ConstantHazard,
    DCMModel,
    DirichletMultinomialModel,
    ExactBOCPD,
    GaussianModel,
    ParticleBOCPD,
)

LAMBDA = 4.0


def normal_gamma_log_marginal(x, mu0=0.0, kappa0=1.0, alpha0=1.0, beta0=1.0):
    """Closed-form log marginal likelihood of a Gaussian segment (Murphy 2007, eq. 95)."""
    n = len(x)
    mean = np.mean(x)
    kappa_n = kappa0 + n
    alpha_n = alpha0 + n / 2
    beta_n = beta0 + 0.5 * np.sum((x - mean) ** 2) + kappa0 * n * (mean - mu0) ** 2 / (2 * kappa_n)
    return (gammaln(alpha_n) - gammaln(alpha0) + alpha0 * np.log(beta0) - alpha_n * np.log(beta_n)
            + 0.5 * np.log(kappa0 / kappa_n) - 0.5 * n * np.log(2 * np.pi))


def dirichlet_multinomial_log_marginal(x, alpha0):
    """Closed form: product of multinomial coefficients times B(alpha0 + counts) / B(alpha0)."""
    x = np.asarray(x, dtype=float)
    counts = x.sum(axis=0)
    coef = np.sum(gammaln(x.sum(axis=1) + 1) - gammaln(x + 1).sum(axis=1))
    return (coef + gammaln(alpha0.sum()) - gammaln(alpha0.sum() + counts.sum())
            + np.sum(gammaln(alpha0 + counts) - gammaln(alpha0)))


def sequential_log_marginal(model, x):
    """Segment likelihood as a product of the model's own predictives (for online-alpha DCM)."""
    state = model.prior_state()
    total = 0.0
    for row in x:
        total += model.log_predictive(state, row)[0]
        state = model.update(state, row)
    return total


def brute_force(data, segment_log_marginal):
    """log p(c_t = r | y_0:t) for every t by enumerating every segmentation of y_0:t.

    Also returns the MAP segmentation of the whole series.
    """
    log_h, log_stay = np.log(1 / LAMBDA), np.log(1 - 1 / LAMBDA)
    cache = {}

    def seg(a, b):
        if (a, b) not in cache:
            cache[(a, b)] = segment_log_marginal(data[a:b])
        return cache[(a, b)]

    posteriors = []
    best = None
    n = len(data)
    for t in range(n):
        joint = {}
        for mask in itertools.product([0, 1], repeat=t):
            starts = [0] + [k + 1 for k, m in enumerate(mask) if m]
            bounds = [*starts, t + 1]
            log_p = sum(log_h if m else log_stay for m in mask)
            log_p += sum(seg(a, b) for a, b in itertools.pairwise(bounds))
            r = t - starts[-1]
            joint.setdefault(r, []).append(log_p)
            if t == n - 1 and (best is None or log_p > best[0]):
                best = (log_p, starts[1:])
        values = {r: logsumexp(v) for r, v in joint.items()}
        norm = logsumexp(list(values.values()))
        posteriors.append({r: v - norm for r, v in values.items()})
    return posteriors, best[1]


def run_filter(detector, data):
    out = []
    for row in data:
        detector.update(row)
        out.append(dict(zip(detector.run_lengths.tolist(), detector.log_probs.tolist(),
                            strict=True)))
    return out


def assert_posteriors_equal(got, expected, atol=1e-10):
    for t, (g, e) in enumerate(zip(got, expected, strict=True)):
        assert set(g) == set(e), f"step {t}: run lengths differ"
        for r in e:
            assert np.exp(g[r]) == pytest.approx(np.exp(e[r]), abs=atol), (t, r)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_exact_gaussian_equals_enumeration(seed):
    rng = np.random.default_rng(seed)
    data = np.r_[rng.normal(0, 1, 5), rng.normal(3, 0.5, 6)][:, None]
    expected, best = brute_force(data[:, 0], normal_gamma_log_marginal)
    detector = ExactBOCPD(GaussianModel(), ConstantHazard(LAMBDA))
    assert_posteriors_equal(run_filter(detector, data), expected)
    assert detector.changepoints().tolist() == best


def test_exact_multivariate_gaussian_equals_enumeration():
    rng = np.random.default_rng(7)
    data = np.r_[rng.normal(0, 1, (5, 2)), rng.normal([2, -2], 1, (5, 2))]

    def marginal(x):
        return sum(normal_gamma_log_marginal(x[:, d]) for d in range(x.shape[1]))

    expected, best = brute_force(data, marginal)
    detector = ExactBOCPD(GaussianModel(dim=2), ConstantHazard(LAMBDA))
    assert_posteriors_equal(run_filter(detector, data), expected)
    assert detector.changepoints().tolist() == best


@pytest.mark.parametrize("seed", [0, 3])
def test_exact_dirichlet_multinomial_equals_enumeration(seed):
    rng = np.random.default_rng(seed)
    alpha0 = np.full(4, 0.7)
    data = np.r_[rng.multinomial(20, [0.7, 0.1, 0.1, 0.1], 5),
                 rng.multinomial(20, [0.1, 0.1, 0.1, 0.7], 5)]
    expected, best = brute_force(data, lambda x: dirichlet_multinomial_log_marginal(x, alpha0))
    detector = ExactBOCPD(DirichletMultinomialModel(alpha0=alpha0), ConstantHazard(LAMBDA))
    assert_posteriors_equal(run_filter(detector, data), expected)
    assert detector.changepoints().tolist() == best


def test_exact_dcm_equals_enumeration():
    rng = np.random.default_rng(5)
    model = DCMModel(alpha0=np.full(5, 0.5), cap=3)  # a small cap exercises the exact tail
    data = np.r_[rng.multinomial(15, [0.6, 0.1, 0.1, 0.1, 0.1], 5),
                 rng.multinomial(15, [0.1, 0.1, 0.1, 0.1, 0.6], 5)]
    expected, best = brute_force(data, lambda x: sequential_log_marginal(model, x))
    detector = ExactBOCPD(DCMModel(alpha0=np.full(5, 0.5), cap=3), ConstantHazard(LAMBDA))
    assert_posteriors_equal(run_filter(detector, data), expected)
    assert detector.changepoints().tolist() == best


@pytest.mark.parametrize("seed", [0, 1])
def test_particles_with_enough_particles_equal_exact(seed):
    rng = np.random.default_rng(seed)
    data = np.r_[rng.normal(0, 1, 20), rng.normal(4, 1, 20)][:, None]
    exact = run_filter(ExactBOCPD(GaussianModel(), ConstantHazard(10)), data)
    particles = run_filter(
        ParticleBOCPD(GaussianModel(), ConstantHazard(10), n_particles=len(data), rng=seed), data)
    assert_posteriors_equal(particles, exact, atol=1e-12)


def test_truncation_keeps_a_long_segment_whole():
    """``max_run_length`` caps the run lengths kept and moves the longer runs' mass to the
    longest kept: inside a segment longer than the cap the most probable run stays at the
    cap (dropping that mass renormalised it onto short runs, as after a change)."""
    rng = np.random.default_rng(0)
    data = rng.normal(size=300)
    capped = ExactBOCPD(GaussianModel(), ConstantHazard(250), max_run_length=50)
    whole = ExactBOCPD(GaussianModel(), ConstantHazard(250))
    for t, x in enumerate(data):
        step = capped.update(x)
        whole.update(x)
        assert capped.run_lengths.max() < 50
        assert np.isclose(logsumexp(capped.log_probs), 0.0)
        # The MAP run stays at the cap, not a few samples after a false change (it fell to
        # 22 samples here).
        assert step.map_run_length == min(t, 50)
    assert whole.changepoints().size == 0
    # Its MAP segmentation cuts the segment into pieces of at most the cap, as documented.
    assert np.diff(np.r_[0, capped.changepoints(), 300]).max() <= 50


def test_truncation_with_pruning_never_empties_the_posterior():
    """Pruning kept the most probable run and truncation then dropped it: every hypothesis
    gone, a crash at the next sample (short segments, a cap of 3)."""
    rng = np.random.default_rng(63)
    data = np.concatenate([rng.normal(rng.uniform(-5, 5), 1, rng.integers(3, 10))
                           for _ in range(6)])
    bocpd = ExactBOCPD(GaussianModel(), ConstantHazard(10), prune_threshold=0.2,
                       max_run_length=3)
    for x in data:
        bocpd.update(np.array([x]))
        assert 1 <= bocpd.run_lengths.size <= 3 and bocpd.run_lengths.max() < 3
        assert np.isclose(logsumexp(bocpd.log_probs), 0.0)


def test_log1mexp_is_accurate_and_quiet_at_a_certain_change():
    import warnings

    from pliss.changepoint.filter import log1mexp

    log_p = np.array([0.0, -1e-20, np.log(0.5), -30.0, -800.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # log(0) warned at log_p = 0
        got = log1mexp(log_p)
    assert got[0] == -np.inf
    # log(1 - e^x) ~ log(-x) near 0 and ~ -e^x far below it; log(1 - 1/2) = log(1/2).
    np.testing.assert_allclose(got[1:], [np.log(1e-20), np.log(0.5), -np.exp(-30.0), 0.0],
                               rtol=1e-12)


@pytest.mark.parametrize("threshold", [1e-3, 0.05])
def test_truncation_with_pruning_keeps_a_long_run_to_take_the_mass(threshold):
    """With pruning the run at the cap is rarely there: the longer runs' mass went to the
    longest run that survived, as short as run 0, and the long segment's statistics were
    reset as after a change (the MAP run fell from 50 to 1)."""
    data = np.random.default_rng(0).normal(size=300)
    bocpd = ExactBOCPD(GaussianModel(), ConstantHazard(250), max_run_length=50,
                       prune_threshold=threshold)
    for t, x in enumerate(data):
        step = bocpd.update(x)
        assert bocpd.run_lengths.max() < 50 and bocpd.run_lengths.size <= 3 + 1 / threshold
        if t >= 50:
            assert step.map_run_length >= 25, (t, step.map_run_length)
