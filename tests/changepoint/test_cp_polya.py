"""The DCM / Polya distribution: log mass, sufficient statistics, fixed-point and Newton fits."""

import math

import numpy as np
import pytest
from scipy.optimize import minimize
from scipy.special import digamma
from scipy.stats import dirichlet_multinomial

from pliss.changepoint import DCMModel
from pliss.changepoint.gamma_differences import (
    digamma_difference,
    lgamma_difference,
    trigamma_difference,
)
from pliss.changepoint.polya import (
    PolyaStatistics,
    dcm_log_pmf,
    dcm_log_pmf_sparse,
    fit_alpha,
    log_multinomial_coefficient,
)
from pliss.errors import PlissInputError


def sample_dcm(rng, alpha, n_docs, n_words):
    return np.array([rng.multinomial(n_words, rng.dirichlet(alpha)) for _ in range(n_docs)])


def fixed_point_from_stored(histograms, alpha, shape_minus_one=0.0, rate=0.0):
    """Eq. 13 written directly over the stored histograms (the reference)."""
    n_d = histograms.sum(axis=1)
    numerator = (digamma(histograms + alpha) - digamma(alpha)).sum(axis=0)
    denominator = (digamma(n_d + alpha.sum()) - digamma(alpha.sum())).sum()
    return (alpha * numerator + shape_minus_one) / (denominator + rate)


def test_log_pmf_equals_scipy():
    rng = np.random.default_rng(0)
    alpha = rng.gamma(1.0, 1.0, 40) + 0.01
    docs = sample_dcm(rng, alpha, 20, 150)
    expected = np.array([dirichlet_multinomial.logpmf(d, alpha, d.sum()) for d in docs])
    np.testing.assert_allclose(dcm_log_pmf(docs, alpha), expected, rtol=0, atol=1e-10)
    alphas = np.stack([alpha, alpha * 2.0])
    for doc, value in zip(docs, expected, strict=True):
        got = dcm_log_pmf_sparse(doc, alphas)
        assert got[0] == pytest.approx(value, abs=1e-10)
        assert got[1] == pytest.approx(dirichlet_multinomial.logpmf(doc, alpha * 2, doc.sum()),
                                       abs=1e-10)


def test_statistics_log_likelihood_equals_sum_of_pmfs():
    rng = np.random.default_rng(1)
    alpha = rng.gamma(0.5, 2.0, 30) + 0.01
    docs = sample_dcm(rng, alpha, 50, 300)  # counts well above the cap exercise the tail
    stats = PolyaStatistics.from_histograms(docs, cap=4)
    assert stats.tail, "expected counts above the cap"
    probe = rng.gamma(1.0, 1.0, 30) + 0.1
    assert stats.log_likelihood(probe) == pytest.approx(dcm_log_pmf(docs, probe).sum(), abs=1e-8)


def test_merged_statistics_are_those_of_all_the_histograms():
    rng = np.random.default_rng(7)
    alpha = rng.gamma(0.5, 2.0, 30) + 0.01
    first, second = sample_dcm(rng, alpha, 20, 300), sample_dcm(rng, alpha, 15, 250)
    merged = PolyaStatistics.from_histograms(first, cap=4).merged(
        PolyaStatistics.from_histograms(second, cap=4))
    whole = PolyaStatistics.from_histograms(np.vstack([first, second]), cap=4)
    assert merged.n_docs == 35 and merged.tail == whole.tail and merged.totals == whole.totals
    np.testing.assert_array_equal(merged.exceed, whole.exceed)
    probe = rng.gamma(1.0, 1.0, 30) + 0.1
    assert merged.log_likelihood(probe) == pytest.approx(whole.log_likelihood(probe), abs=1e-8)
    with pytest.raises(PlissInputError, match="capped at 4, got 30 capped at 16"):
        whole.merged(PolyaStatistics.from_histograms(first))


@pytest.mark.parametrize("cap", [1, 4, 16, 64])
def test_fixed_point_from_statistics_equals_stored_histograms(cap):
    rng = np.random.default_rng(2)
    alpha = rng.gamma(0.8, 1.0, 25) + 0.02
    docs = sample_dcm(rng, alpha, 60, 200)
    stats = PolyaStatistics.from_histograms(docs, cap=cap)
    start = np.full(25, 0.7)
    reference = start.copy()
    for _ in range(30):
        reference = fixed_point_from_stored(docs, reference)
    fit = fit_alpha(stats, method="fixed-point", alpha_init=start, max_iter=30, tol=0)
    np.testing.assert_allclose(fit.alpha, reference, rtol=1e-8)


def test_ml_alpha_recovery_and_direct_maximisation():
    rng = np.random.default_rng(3)
    alpha = rng.gamma(2.0, 0.5, 12) + 0.2
    docs = sample_dcm(rng, alpha, 3000, 120)
    stats = PolyaStatistics.from_histograms(docs)
    newton = fit_alpha(stats, method="newton")
    fixed = fit_alpha(stats, method="fixed-point", max_iter=20000, tol=1e-12)
    assert newton.converged and fixed.converged
    assert newton.n_iter < fixed.n_iter / 5, "Newton should need far fewer iterations"
    np.testing.assert_allclose(newton.alpha, fixed.alpha, rtol=1e-6)
    np.testing.assert_allclose(newton.alpha, alpha, rtol=0.1)  # 3000 documents
    # A generic optimiser on log(alpha) reaches the same maximum.
    result = minimize(lambda la: -stats.log_likelihood(np.exp(la)), np.log(np.full(12, 1.0)),
                      method="L-BFGS-B", options={"maxiter": 2000, "ftol": 1e-15, "gtol": 1e-10})
    assert -result.fun == pytest.approx(newton.log_likelihood, abs=1e-4)
    assert newton.log_likelihood >= -result.fun - 1e-6
    np.testing.assert_allclose(np.exp(result.x), newton.alpha, rtol=1e-3)


def test_map_fit_stays_at_prior_without_data_and_newton_agrees():
    rng = np.random.default_rng(4)
    prior = rng.gamma(1.0, 1.0, 10) + 0.1
    docs = sample_dcm(rng, prior * 3, 2, 50)
    stats = PolyaStatistics.from_histograms(docs)
    newton = fit_alpha(stats, method="newton", prior_alpha=prior, prior_strength=5.0)
    fixed = fit_alpha(stats, method="fixed-point", prior_alpha=prior, prior_strength=5.0,
                      max_iter=100000, tol=1e-13)
    np.testing.assert_allclose(newton.alpha, fixed.alpha, rtol=1e-6)
    assert np.all(newton.alpha > 0)
    empty = PolyaStatistics(dim=10)
    at_prior = fit_alpha(empty, method="fixed-point", prior_alpha=prior, prior_strength=1.0)
    np.testing.assert_allclose(at_prior.alpha, prior)


def test_newton_fit_far_from_the_optimum_evaluates_its_objective_sparingly(monkeypatch):
    # Frames of one view, fitted from a start of a quarter of the optimum's precision: there
    # the Hessian is indefinite and a Newton step descends; the fit must take a fixed-point
    # step instead of halving a useless step, and still reach the optimum.
    import pliss.changepoint.polya as polya

    rng = np.random.default_rng(0)
    alpha = rng.gamma(1.0, 1.0, 40) + 0.05
    alpha *= 400.0 / alpha.sum()
    view = rng.dirichlet(alpha)
    docs = np.array([rng.multinomial(2000, rng.dirichlet(4000.0 * view)) for _ in range(12)])
    stats = PolyaStatistics.from_histograms(docs)
    fixed = fit_alpha(stats, method="fixed-point", tol=1e-12, max_iter=100000)
    calls = []
    objective = polya._objective
    monkeypatch.setattr(polya, "_objective", lambda *a: calls.append(1) or objective(*a))
    start = 3.0 * alpha
    newton = fit_alpha(stats, alpha_init=start, tol=1e-10, max_iter=1000)
    assert newton.converged and start.sum() < fixed.alpha.sum() / 4
    np.testing.assert_allclose(newton.alpha, fixed.alpha, rtol=1e-6)
    assert len(calls) <= 2 * newton.n_iter


def test_statistics_count_each_word_s_values_as_defined():
    rng = np.random.default_rng(8)
    docs = rng.integers(0, 12, size=(25, 9)) * rng.integers(0, 2, size=(25, 9))
    stats = PolyaStatistics.from_histograms(docs, cap=5)
    for j in range(5):
        np.testing.assert_array_equal(stats.exceed[:, j], (docs > j).sum(axis=0))
    rows, words = np.nonzero(docs >= 5)
    pairs = sorted(zip(words.tolist(), docs[rows, words].tolist(), strict=True))
    assert list(stats.tail) == sorted(set(pairs))
    assert stats.tail == {pair: pairs.count(pair) for pair in set(pairs)}


def test_online_dcm_alpha_converges_to_the_batch_map_fit():
    rng = np.random.default_rng(5)
    alpha0 = np.full(15, 0.5)
    docs = sample_dcm(rng, rng.gamma(1.0, 1.0, 15) + 0.1, 8, 80)
    model = DCMModel(alpha0=alpha0, prior_strength=2.0, n_iter=3000)
    state = model.prior_state()
    for doc in docs:
        state = model.update(state, doc)
    stats = PolyaStatistics.from_histograms(docs)
    a0 = alpha0.sum()
    per_doc = np.mean(digamma(docs.sum(axis=1) + a0) - digamma(a0))
    batch = fit_alpha(stats, method="newton", prior_alpha=alpha0, prior_strength=2.0 * per_doc)
    np.testing.assert_allclose(state["alpha"][0], batch.alpha, rtol=1e-6)


def test_empty_histograms_weigh_nothing_in_the_online_fit():
    """A segment's prior weighs ``prior_strength`` frames of what its frames carry: empty
    histograms among them (frames without features) change neither the per-frame rate nor
    the fit the online estimate converges to."""
    rng = np.random.default_rng(5)
    alpha0 = np.full(15, 0.5)
    docs = sample_dcm(rng, rng.gamma(1.0, 1.0, 15) + 0.1, 8, 80)
    gaps = np.zeros((3 * len(docs), 15), dtype=docs.dtype)
    gaps[::3] = docs
    model = DCMModel(alpha0=alpha0, prior_strength=2.0, n_iter=3000)
    states = []
    for stream in (docs, gaps):
        state = model.prior_state()
        for doc in stream:
            state = model.update(state, doc)
        states.append(state)
    rates = [model.prior_rate_per_frame(PolyaStatistics.from_histograms(h)) for h in (docs, gaps)]
    assert rates[1] == pytest.approx(rates[0], rel=1e-12) and rates[0] > 0
    np.testing.assert_allclose(states[1]["alpha"][0], states[0]["alpha"][0], rtol=1e-6)


def test_one_frame_segment_is_not_degenerate():
    model = DCMModel(alpha0=np.full(6, 0.5))
    state = model.update(model.prior_state(), np.array([10, 0, 0, 0, 0, 0]))
    alpha = state["alpha"][0]
    assert np.all(alpha > 0.1), "unseen words keep a share of the prior"
    assert alpha[0] > 0.5
    assert np.isfinite(model.log_predictive(state, np.array([0, 0, 0, 0, 0, 10]))[0])


def test_all_zero_histograms_leave_alpha_unchanged():
    model = DCMModel(alpha0=np.full(4, 0.5))
    state = model.update(model.prior_state(), np.zeros(4, dtype=int))
    np.testing.assert_array_equal(state["alpha"][0], np.full(4, 0.5))
    assert model.log_predictive(state, np.zeros(4, dtype=int))[0] == pytest.approx(0.0)


def test_bad_counts_are_rejected():
    model = DCMModel(alpha0=np.ones(3))
    for bad in ([1, -1, 0], [0.5, 1, 1], [1, 2], [np.nan, 1, 1]):
        with pytest.raises(PlissInputError):
            model.check_sample(np.array(bad, dtype=float))
    with pytest.raises(PlissInputError, match="alpha0"):
        DCMModel(alpha0=np.array([1.0, 0.0]))


@pytest.mark.parametrize("a", [0.3, 50.0, 99.0, 101.0, 9.9e3, 1.0e4 + 1, 3.7e5, 2.0e9, 1.0e15])
@pytest.mark.parametrize("d", [1, 3, 16, 2000])
def test_polygamma_differences_keep_their_digits_for_large_alpha(a, d):
    # For whole d the differences are finite sums, summed here exactly term by term.
    j = np.arange(d, dtype=float)
    assert lgamma_difference(a, d) == pytest.approx(math.fsum(np.log(a + j)), rel=1e-13)
    assert digamma_difference(a, d) == pytest.approx(math.fsum(1.0 / (a + j)), rel=1e-13)
    assert trigamma_difference(a, d) == pytest.approx(-math.fsum(1.0 / (a + j) ** 2), rel=1e-12)


def test_fit_of_under_dispersed_histograms_approaches_the_multinomial():
    # Histograms less variable than multinomial draws (e.g. proportionally thinned frames)
    # have their maximum likelihood at alpha -> infinity; the fit must climb towards the
    # multinomial limit, never past it into numerical garbage.
    rng = np.random.default_rng(3)
    p = rng.dirichlet(np.ones(64))
    histograms = np.floor(p[None, :] * 2000 + rng.random((40, 64)) * 0.5).astype(int)
    stats = PolyaStatistics.from_histograms(histograms)
    fit = fit_alpha(stats, method="newton", max_iter=300)
    pooled = histograms.sum(axis=0) / histograms.sum()
    multinomial = float(np.sum(log_multinomial_coefficient(histograms))
                        + (histograms * np.log(np.maximum(pooled, 1e-300))).sum())
    assert fit.log_likelihood <= multinomial + 1e-6
    assert fit.log_likelihood >= multinomial - 1.0
    assert np.all(np.isfinite(fit.alpha))


def test_dcm_model_with_another_cap_keeps_its_settings_and_results():
    from pliss.changepoint import DCMModel

    rng = np.random.default_rng(2)
    docs = rng.poisson(2.0, (6, 12))
    docs[0, 3] = 40  # above either cap: kept in the exact tail
    narrow = DCMModel(alpha0=np.full(12, 0.5), prior_strength=3.0, n_iter=2, cap=4,
                      refit_window=5)
    wide = narrow.with_cap(32)
    assert (wide.cap, wide.prior_strength, wide.n_iter, wide.refit_window) == (32, 3.0, 2, 5)
    states = [model.prior_state() for model in (narrow, wide)]
    for row in docs:
        states = [m.update(s, row) for m, s in zip((narrow, wide), states, strict=True)]
    np.testing.assert_allclose(states[0]["alpha"], states[1]["alpha"], rtol=1e-7)
    np.testing.assert_allclose(narrow.segment_log_likelihoods(states[0], np.ones(12)),
                               wide.segment_log_likelihoods(states[1], np.ones(12)), rtol=1e-7)
