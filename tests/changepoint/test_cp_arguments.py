"""segment() and the observation models refuse their arguments by name."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.changepoint import (
    ConstantHazard,
    DirichletMultinomialModel,
    GaussianModel,
    segment,
)
from pliss.errors import PlissInputError

SERIES = np.random.default_rng(0).normal(size=40)


@pytest.mark.parametrize("options, message", [
    # A NaN mean put a change at every sample; a mean of the wrong length was NumPy's error.
    (dict(mu0=np.nan), r"mu0: expected finite values, got nan"),
    (dict(dim=3, mu0=[0.0, 1.0]), r"mu0: expected one value or dim = 3 values, got 2"),
    (dict(beta0=-1.0), r"beta0: expected values > 0, got -1.0"),
    (dict(alpha0=np.inf), r"alpha0: expected finite values"),
])
def test_gaussian_priors_are_checked(options, message):
    with pytest.raises(PlissInputError, match=message):
        GaussianModel(**options)


def test_segment_names_what_it_cannot_use():
    with pytest.raises(PlissInputError, match=r"hazard: expected a Hazard \(e.g. "
                                              r"ConstantHazard\(250\)"):
        segment(SERIES, GaussianModel(), hazard=100)
    with pytest.raises(PlissInputError, match="rng: only with method='particles'"):
        segment(SERIES, GaussianModel(), rng=3)
    with pytest.raises(PlissInputError, match="prune_threshold: only with method='exact'"):
        segment(SERIES, GaussianModel(), method="particles", prune_threshold=1e-6)
    with pytest.raises(PlissInputError, match="max_run_length: only with method='exact'"):
        segment(SERIES, GaussianModel(), method="particles", max_run_length=10)
    counts = np.ones((10, 3))
    counts[4, 0] = -1
    with pytest.raises(PlissInputError, match=r"data row 4: sample: expected non-negative"):
        segment(counts, DirichletMultinomialModel(alpha0=np.ones(3)))
    with pytest.raises(PlissInputError, match=r"data row 0: sample: expected a histogram of 1"):
        segment(counts, DirichletMultinomialModel(alpha0=np.ones(1)))
    found = segment(SERIES, GaussianModel(dim=1, mu0=[0.0]), hazard=ConstantHazard(50))
    assert found.cp_probability.shape == (40,)


def test_a_gaussian_sample_too_large_to_square_is_refused():
    """As ``pliss segment`` refuses it: squared, 1e160 overflows and the run would be NaN."""
    from pliss.changepoint import GaussianModel, segment

    with pytest.raises(PlissInputError, match=r"sample: expected magnitudes of at most 1e\+150"):
        segment(np.array([0.0, 1e160, 0.0]), GaussianModel())
    assert np.isfinite(segment(np.array([0.0, 1e140, 0.0]), GaussianModel()).log_evidence)
    with pytest.raises(PlissInputError, match=r"mu0: expected magnitudes .* got 1e\+200 at 1"):
        GaussianModel(dim=2, mu0=[0.0, 1e200])  # a prior as pliss segment --prior refuses it
