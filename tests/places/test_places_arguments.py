"""Arguments of the places' API refused by name where they would fail later, or fit nonsense."""

from __future__ import annotations

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.places import PlaceLabeler, fit_place_models, learn_prior, unsupervised_prior

HISTOGRAMS = np.random.default_rng(0).integers(1, 5, (30, 8))
LABELS = np.array(["kitchen"] * 15 + ["hall"] * 15)


@pytest.mark.parametrize("value", [-3, 0, 2.5, "model", True])
def test_a_thinning_is_a_count_or_none(value):
    # They failed at the first frame with NumPy's errors (or blamed the histograms).
    message = r"max_total: expected a whole number of counts >= 1 a frame, or None"
    with pytest.raises(PlissInputError, match=message):
        PlaceLabeler(alpha0=np.ones(8), max_total=value)
    with pytest.raises(PlissInputError, match=message):
        fit_place_models(HISTOGRAMS, LABELS, max_total=value)


def test_other_arguments_are_named():
    with pytest.raises(PlissInputError, match="frame_total: expected a finite number > 0"):
        PlaceLabeler(alpha0=np.ones(8), frame_total=-3)
    with pytest.raises(PlissInputError, match=r"labels: expected 30 labels \(one per "
                                              r"histogram, shape \(30,\)\), got shape \(30, 1\)"):
        fit_place_models(HISTOGRAMS, LABELS[:, None])
    with pytest.raises(PlissInputError, match=r"include: expected a tuple of label names, got "
                                              r"the string 'transition'"):
        fit_place_models(HISTOGRAMS, LABELS, include="transition")
    for sample in (0, 1):
        with pytest.raises(PlissInputError, match="prior_sample"):
            fit_place_models(HISTOGRAMS, LABELS, prior_sample=sample)
    # One frame fitted a point mass as the prior (entries of 1e8 beside 1e-3).
    with pytest.raises(PlissInputError, match="the prior is fitted to 2 frames or more, got 1"):
        learn_prior(HISTOGRAMS[:1])
    with pytest.raises(PlissInputError, match="the prior is fitted to 2 frames or more, got 1"):
        unsupervised_prior(HISTOGRAMS[:1])
    assert PlaceLabeler(alpha0=np.ones(8), max_total=None, frame_total=40).frame_total == 40
    assert fit_place_models(HISTOGRAMS, LABELS, max_total=None).names == ("hall", "kitchen")
