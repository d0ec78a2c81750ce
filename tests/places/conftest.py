"""A small synthetic world shared by the place tests (built once per session)."""

import numpy as np
import pytest

from pliss.places import fit_place_models, make_place_stream, training_set
from pliss.places.novelty import calibrate_places

DIM = 256
TOTAL = 400


@pytest.fixture(scope="session")
def world():
    stream = make_place_stream(n_known=5, n_unseen=2, dim=DIM, frame_total=TOTAL, n_visits=16,
                               dwell=(50, 110), precision=200.0, rng=11)
    histograms, labels = training_set(stream, per_place=80, rng=12)
    places = fit_place_models(histograms, labels, rng=13)
    places = calibrate_places(places, replicates=150, rng=14)
    return stream, places, (histograms, labels)


@pytest.fixture
def rng():
    return np.random.default_rng(0)
