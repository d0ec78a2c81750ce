import numpy as np

from pliss.places.views import pooled_correlation, view_concentration


def _window(theta, concentration, totals, rng):
    views = rng.dirichlet(concentration * theta, size=len(totals))
    return np.vstack([rng.multinomial(n, p) for n, p in zip(totals, views, strict=True)])


def test_pooled_correlation_recovers_the_precision_with_unequal_totals():
    """Windows of 8 frames of 100-900 counts around their own view: the moment equation
    gives ``1 / (1 + c)`` without bias; empty frames are skipped, not counted."""
    rng = np.random.default_rng(0)
    for concentration in (50.0, 500.0):
        windows = []
        for _ in range(300):
            theta = rng.dirichlet(np.full(128, 0.5))
            window = _window(theta, concentration, rng.integers(100, 900, size=8), rng)
            windows.append(np.vstack([window, np.zeros((1, 128), dtype=np.int64)]))
        rho = pooled_correlation(windows)
        assert 0.9 < (1.0 / rho - 1.0) / concentration < 1.1
    assert pooled_correlation([np.zeros((8, 4)), np.ones((1, 4))]) is None


def test_view_concentration_carries_the_ratio_over():
    np.testing.assert_allclose(view_concentration(np.array([99.0, 199.0]), 1.5), [149.0, 299.0])
    assert view_concentration(99.0, 1.0) == 99.0
