"""The novelty test's thresholds at their edges: the bootstrap's own quantile, raised only by
a held-out level, and thresholds between calibrated lengths."""

import numpy as np
import pytest

from pliss.places.novelty import Calibration, thresholds_from


def test_thresholds_are_the_bootstrap_quantile_at_one_minus_the_level():
    draws = np.random.default_rng(0).normal(size=(500, 3))
    np.testing.assert_array_equal(thresholds_from(draws, 0.01), np.quantile(draws, 0.99, axis=0))
    np.testing.assert_array_equal(thresholds_from(draws, 0.05), np.quantile(draws, 0.95, axis=0))
    # A held-out level raises a threshold to mean + q sd, never lowers it; nan leaves it.
    raised = thresholds_from(draws, 0.01, level_quantiles=np.array([10.0, -10.0, np.nan]))
    mean, sd = draws.mean(axis=0), draws.std(axis=0)
    assert raised[0] == pytest.approx(mean[0] + 10 * sd[0])
    assert raised[1:] == pytest.approx(np.quantile(draws, 0.99, axis=0)[1:])


def test_a_threshold_between_calibrated_lengths_is_interpolated():
    calibration = Calibration(np.array([1, 3]), np.array([1.0, 3.0]), 0.01, np.nan)
    assert calibration.threshold(2) == pytest.approx(2.0)
    assert calibration.threshold(1) == 1.0 and calibration.threshold(40) == 3.0
    assert calibration.max_length == 3
