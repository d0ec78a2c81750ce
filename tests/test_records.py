"""The value records (frozen dataclasses holding arrays) compare by value and print short."""

from __future__ import annotations

import copy
from dataclasses import replace

import numpy as np
import pytest

from pliss.changepoint import ConstantHazard, ExactBOCPD, GaussianModel, segment
from pliss.features.codebook import Codebook, load_codebook, save_codebook
from pliss.io.run import RunWriter, read_run
from pliss.pipeline import ModelBundle
from pliss.places import (
    PlaceLabeler,
    PlaceModels,
    calibrate_places,
    fit_place_models,
    make_place_stream,
    training_set,
)


@pytest.fixture(scope="module")
def places():
    stream = make_place_stream(n_known=3, n_unseen=0, dim=32, frame_total=200, n_visits=5,
                               dwell=(15, 30), rng=1)
    models = calibrate_places(fit_place_models(*training_set(stream, per_place=20, rng=0),
                                               rng=0), replicates=20, rng=0)
    return stream, models


def test_records_compare_by_value(tmp_path, places):
    """A dataclass's own == raised on array fields (the truth value of an array is
    ambiguous); a record equals another of its class with equal fields."""
    stream, models = places
    models.save(tmp_path / "places.npz")
    assert models == PlaceModels.load(tmp_path / "places.npz") == copy.deepcopy(models)
    assert models != fit_place_models(*training_set(stream, per_place=20, rng=1), rng=0)
    assert models != "places"
    viewed = fit_place_models(*training_set(stream, per_place=20, rng=0), rng=0, keep_views=True)
    viewed.save(tmp_path / "views.npz")  # a record (the training views) inside a record
    assert viewed == PlaceModels.load(tmp_path / "views.npz") and viewed != models
    nan = replace(models, heldout_quantiles=np.full(10, np.nan))
    assert nan == copy.deepcopy(nan)  # NaN where nothing was measured equals NaN
    first = [PlaceLabeler(places=models, rng=5).update(x) for x in stream.histograms[:3]]
    again = [PlaceLabeler(places=models, rng=5).update(x) for x in stream.histograms[:3]]
    assert first == again and first[0] != first[1]
    with pytest.raises(TypeError, match="unhashable"):
        hash(first[0])
    series = np.r_[np.zeros(20), np.full(20, 4.0)]
    assert segment(series, GaussianModel()) == segment(series, GaussianModel())
    assert segment(series, GaussianModel()) != segment(series[:30], GaussianModel())
    codebook = Codebook("sift", np.eye(3, 128, dtype=np.float32), np.zeros(128, np.float32),
                        np.ones(128, np.float32))
    save_codebook(tmp_path / "words.npz", codebook)
    assert load_codebook(tmp_path / "words.npz") == codebook  # its source is not compared
    with RunWriter(tmp_path / "run", label_names=["a", "b"]) as writer:
        writer.write({"frame": 0, "label": "a", "distribution": {"a": 0.5, "b": 0.5}})
    assert read_run(tmp_path / "run") == read_run(tmp_path / "run")


def test_the_main_objects_print_what_they_are(tmp_path, places):
    stream, models = places
    labeler = PlaceLabeler(places=models, rng=5)
    for x in stream.histograms[:4]:
        labeler.update(x)
    bundle = ModelBundle(kind="centrist3", levels=1, max_side=640, codebook=None, places=models)
    with RunWriter(tmp_path / "run", label_names=["a"]) as writer:
        writer.write({"frame": 0, "label": "a", "distribution": {"a": 1.0}})
    printed = {
        "stream": repr(stream), "models": repr(models), "labeler": repr(labeler),
        "filter": repr(labeler.filter), "bundle": repr(bundle),
        "run": repr(read_run(tmp_path / "run")),
        "segmentation": repr(segment(np.r_[np.zeros(20), np.ones(20)], GaussianModel())),
        "exact": repr(ExactBOCPD(GaussianModel(), ConstantHazard(50.0))),
    }
    for name, text in printed.items():
        assert "array(" not in text and " at 0x" not in text and len(text) < 400, (name, text)
        kind = {"models": "PlaceModels", "labeler": "PlaceLabeler", "run": "Run",
                "filter": "ParticleBOCPD", "bundle": "ModelBundle", "stream": "PlaceStream",
                "segmentation": "Segmentation", "exact": "ExactBOCPD"}[name]
        assert text.startswith(kind + "("), (name, text)
    assert "names=('place-0', 'place-1', 'place-2'), dim=32, thresholds: 10 lengths" in (
        printed["models"])
    assert printed["labeler"] == ("PlaceLabeler(supervised, labels=('place-0', 'place-1', "
                                  "'place-2'), frames=4, filter=ParticleBOCPD)")
    assert "n_particles=100, frames=4, hypotheses=" in printed["filter"]
    assert "frames=1, labels=('a',), complete=True" in printed["run"]
    assert printed["segmentation"].startswith("Segmentation(n=40, changepoints=[20]")
