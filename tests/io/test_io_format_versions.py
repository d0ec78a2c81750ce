"""Every reader of the toolkit's files takes one rule for their ``version``: an integer from 1
to the version it knows, else an error naming the file (a float, a string or no version was
read as 1, or raised an unnamed ValueError or TypeError)."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.features.codebook import Codebook, load_codebook, save_codebook
from pliss.io.run import RunWriter, read_run
from pliss.io.sequence import Sequence
from pliss.pipeline import ModelBundle
from pliss.places import fit_place_models, make_place_stream, training_set
from pliss.places.models import PlaceModels


def _json_version(path, version):
    meta = json.loads(path.read_text())
    if version is _MISSING:
        del meta["version"]
    else:
        meta["version"] = version
    path.write_text(json.dumps(meta))


def _npz_version(path, version):
    fields = dict(np.load(path))
    if version is _MISSING:
        del fields["version"]
    else:
        fields["version"] = np.array(version)
    np.savez(path, **fields)


_MISSING = object()


def _run(tmp_path):
    with RunWriter(tmp_path / "run", label_names=["a"]) as writer:
        writer.write({"frame": 0, "label": "a", "distribution": {"a": 1.0}})
    return tmp_path / "run" / "run.json", _json_version, lambda: read_run(tmp_path / "run")


def _sequence(tmp_path):
    folder = tmp_path / "seq"
    folder.mkdir()
    (folder / "sequence.json").write_text(json.dumps(
        {"format": "pliss-sequence", "version": 1, "n_frames": 0}))
    return folder / "sequence.json", _json_version, lambda: Sequence(folder)


def _codebook(tmp_path):
    path = tmp_path / "words.npz"
    save_codebook(path, Codebook("sift", np.ones((4, 128), np.float32),
                                 np.zeros(128, np.float32), np.ones(128, np.float32)))
    return path, _npz_version, lambda: load_codebook(path)


def _places(tmp_path):
    stream = make_place_stream(n_known=2, n_unseen=0, dim=32, frame_total=100, n_visits=3,
                               dwell=(10, 20), rng=1)
    path = tmp_path / "places.npz"
    fit_place_models(*training_set(stream, per_place=10, rng=0), rng=0).save(path)
    return path, _npz_version, lambda: PlaceModels.load(path)


def _bundle(tmp_path):
    stream = make_place_stream(n_known=2, n_unseen=0, dim=256, frame_total=100, n_visits=3,
                               dwell=(10, 20), rng=1)
    places = fit_place_models(*training_set(stream, per_place=10, rng=0), rng=0)
    ModelBundle(kind="centrist3", levels=0, max_side=None, codebook=None,
                places=places).save(tmp_path / "model")
    return (tmp_path / "model" / "model.json", _json_version,
            lambda: ModelBundle.load(tmp_path / "model"))


@pytest.mark.parametrize("make", [_run, _sequence, _codebook, _places, _bundle])
@pytest.mark.parametrize("version", [1.7, "1", "abc", None, 0, -3, 2, True, _MISSING],
                         ids=["1.7", "'1'", "abc", "None", "0", "-3", "2", "True", "missing"])
def test_a_version_other_than_a_known_integer_is_refused_naming_the_file(tmp_path, make,
                                                                         version):
    path, set_version, read = make(tmp_path)
    read()  # as written: version 1
    if version is None and set_version is _npz_version:
        pytest.skip("an .npz cannot hold None without pickling (which the readers refuse)")
    set_version(path, version)
    # A missing version of a codebook is its missing field; every other, the version's rule.
    refusal = (r"arrays \['version'\]" if make is _codebook and version is _MISSING else
               r"field 'version': this reader knows versions 1 to 1, got "
               + re.escape(repr(None if version is _MISSING else version)) + "$")
    with pytest.raises(PlissInputError, match=refusal) as refused:
        read()
    assert str(path) in str(refused.value)
