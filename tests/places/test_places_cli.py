"""``pliss fit-places`` and ``pliss label`` end to end, and their bad input."""

import json

import numpy as np
import pytest

from pliss.cli import main
from pliss.eval.labels import hungarian_matching


@pytest.fixture
def files(tmp_path, world):
    stream, _, (histograms, labels) = world
    train = tmp_path / "train.npz"
    np.savez(train, histograms=histograms, labels=labels)
    test = tmp_path / "test.npz"
    np.savez(test, histograms=stream.histograms[:400])
    return tmp_path, train, test


def test_fit_then_label(files, world, capsys):
    tmp_path, train, test = files
    places = tmp_path / "places.npz"
    assert main(["fit-places", str(train), "--out", str(places), "--replicates", "100"]) == 0
    capsys.readouterr()
    out_csv = tmp_path / "frames.csv"
    assert main(["label", str(test), "--places", str(places), "--particles", "50", "--json",
                 "--output", str(out_csv)]) == 0
    result = json.loads(capsys.readouterr().out)
    stream = world[0]
    truth = stream.labels[:400]
    assert len(result["labels"]) == 400
    known = np.char.startswith(truth, "place-")
    assert np.mean(np.array(result["labels"])[known] == truth[known]) >= 0.9
    rows = out_csv.read_text().splitlines()
    assert rows[0] == "frame,label,p_label,cp_probability,map_run_length,new_place"
    assert len(rows) == 401


def test_fit_with_views_then_label(files, world, capsys):
    tmp_path, train, test = files
    places = tmp_path / "places.npz"
    assert main(["fit-places", str(train), "--out", str(places), "--replicates", "50",
                 "--views"]) == 0
    capsys.readouterr()
    with np.load(places) as stored:
        assert stored["view_counts"].shape == (len(world[2][1]), stored["alpha0"].shape[0])
    assert main(["label", str(test), "--places", str(places), "--particles", "50",
                 "--json"]) == 0
    labels = np.array(json.loads(capsys.readouterr().out)["labels"])
    truth = world[0].labels[:400]
    known = np.char.startswith(truth, "place-")
    assert np.mean(labels[known] == truth[known]) >= 0.9


def test_label_unsupervised(files, world, capsys):
    _, _, test = files
    assert main(["label", str(test), "--particles", "30", "--calibration-replicates", "60",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["labels"][0] == "new-1"
    assert result["new_places"][0] == {"frame": 0, "label": "new-1"}
    # Without training the places are found, and their revisits recognised: one label a
    # place, matched one-to-one (measured 93 %, 5 labels for the 5 places seen).
    truth = world[0].labels[:400]
    assert hungarian_matching(truth, np.array(result["labels"])).accuracy >= 0.85
    # One new place a place, each found within 10 frames of entering it (measured 7).
    created = [p["frame"] for p in result["new_places"]]
    assert len(created) == len(set(truth))
    entries = np.flatnonzero(truth[1:] != truth[:-1]) + 1
    for frame in created[1:]:
        assert 0 <= frame - entries[entries <= frame].max() <= 10


@pytest.mark.parametrize("argv, strength, segments, tested", [
    ([], 10.0, 100.0, 20.0),  # the unsupervised defaults
    (["--found-place-prior", "4"], 4.0, 100.0, 20.0),
    (["--test-prior-strength", "30"], 10.0, 100.0, 30.0),
    (["--prior-strength", "50"], 10.0, 50.0, 20.0),
])
def test_found_place_prior_reaches_the_labeler(files, capsys, monkeypatch, argv, strength,
                                               segments, tested):
    import pliss.cli.label as label_command

    made = []

    class Recording(label_command.PlaceLabeler):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(label_command, "PlaceLabeler", Recording)
    _, _, test = files
    assert main(["label", str(test), "--particles", "10", "--calibration-replicates", "20",
                 "--json", *argv]) == 0
    assert made[0].new_place_prior_strength == strength  # unsupervised default: 10
    assert made[0].segments.prior_strength == segments
    assert made[0].test.model.prior_strength == tested


def test_bad_inputs_exit_2(files, tmp_path, capsys):
    _, train, test = files
    places = tmp_path / "p.npz"
    assert main(["fit-places", str(test), "--out", str(places)]) == 2
    assert "labels" in capsys.readouterr().err
    assert not places.exists()
    np.savez(tmp_path / "neg.npz", histograms=-np.ones((3, 4)), labels=np.array(["a"] * 3))
    assert main(["fit-places", str(tmp_path / "neg.npz"), "--out", str(places)]) == 2
    assert "non-negative" in capsys.readouterr().err
    np.savez(tmp_path / "ragged.npz", histograms=np.ones((3, 4)), labels=np.array(["a"] * 2))
    assert main(["fit-places", str(tmp_path / "ragged.npz"), "--out", str(places)]) == 2
    assert "one per histogram" in capsys.readouterr().err
    # Histograms of the wrong width for the models.
    assert main(["fit-places", str(train), "--out", str(places), "--replicates", "20"]) == 0
    np.savez(tmp_path / "wide.npz", histograms=np.ones((5, 7), dtype=int))
    assert main(["label", str(tmp_path / "wide.npz"), "--places", str(places)]) == 2
    assert "expected histograms of" in capsys.readouterr().err
    (tmp_path / "corrupt.npz").write_bytes(b"garbage")
    assert main(["label", str(test), "--places", str(tmp_path / "corrupt.npz")]) == 2
    assert "cannot read place models" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["label", str(test), "--places", str(places), "--prior-strength", "-1"])
    assert "--prior-strength: expected a number in [0.001, 1e+06], got -1" in (
        capsys.readouterr().err)
    # Shared views need the trained models' view concentration.
    assert main(["label", str(test), "--shared-views", "--json"]) == 2
    assert "shared_views (--shared-views): needs trained place models" in capsys.readouterr().err
    np.savez(tmp_path / "none.npz", histograms=np.zeros((0, 4), dtype=int))
    assert main(["label", str(tmp_path / "none.npz")]) == 2
    assert "expected at least one histogram, got none" in capsys.readouterr().err
    # A truncated archive (a copy cut short) is named, not a traceback.
    (tmp_path / "cut.npz").write_bytes(places.read_bytes()[:400])
    assert main(["label", str(test), "--places", str(tmp_path / "cut.npz")]) == 2
    assert "cannot read place models" in capsys.readouterr().err
    (tmp_path / "cut-hist.npz").write_bytes(train.read_bytes()[:400])
    assert main(["fit-places", str(tmp_path / "cut-hist.npz"), "--out", str(places)]) == 2
    assert "cut-hist.npz" in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "message"), [
    # An option the run would ignore, or an output it would write in another format.
    (["--places", "PLACES", "--prior-sample", "5"], "--prior-sample: fits the prior of an "
                                                    "unsupervised run"),
    (["--forget-new-places", "--learn-revisits"], "--learn-revisits: teaches the discovered "
                                                  "places a run keeps"),
    (["--output", ""], "--output: expected a path, got ''"),
    (["--output", "OUT.json"], "--output: writes CSV, not '.json' (--json prints JSON)"),
    (["--places", "FOLDER"], "--places: expected a file of place models, found a folder "
                             "(pliss train's model folder holds places.npz)"),
    # These raised ValueError in thinning (numpy's draw from at most 10^9, or an int64 sum
    # that wrapped).
    (["HUGE"], "histograms: histogram 0 totals 1e+12 counts, expected at most 1,000,000,000"),
    (["WRAPPING"], "histograms: histogram 0 totals 1.845e+19 counts"),
])
def test_label_refuses_what_it_would_ignore_or_could_not_draw(files, tmp_path, capsys, argv,
                                                              message):
    _, train, test = files
    places = tmp_path / "p.npz"
    assert main(["fit-places", str(train), "--out", str(places), "--replicates", "20"]) == 0
    (tmp_path / "model").mkdir()
    (tmp_path / "model" / "places.npz").write_bytes(places.read_bytes())
    np.savez(tmp_path / "huge.npz", histograms=np.full((2, 4), 250_000_000_000))
    np.savez(tmp_path / "wrapping.npz", histograms=np.full((2, 4), 2**62))
    names = {"PLACES": str(places), "FOLDER": str(tmp_path / "model"),
             "HUGE": str(tmp_path / "huge.npz"), "WRAPPING": str(tmp_path / "wrapping.npz")}
    argv = [names.get(a, a).replace("OUT", str(tmp_path / "o")) for a in argv]
    if not argv[0].endswith(".npz"):
        argv = [str(test), *argv]
    capsys.readouterr()
    assert main(["label", *argv]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "o.json").exists()


@pytest.mark.parametrize(("argv", "message"), [
    (["fit-places", "TRAIN", "--replicates", "0"], "--replicates: expected an integer >= 1, got 0"),
    (["fit-places", "TRAIN", "--significance", "2"],
     "--significance: expected a number in (0, 1), got 2"),
    (["fit-places", "TRAIN", "--prior-sample", "-3"],
     "--prior-sample: expected an integer >= 1, got -3"),
    (["train", "TRAIN", "--words", "1"], "--words: expected an integer >= 2, got 1"),
    (["train", "TRAIN", "--every", "0"], "--every: expected an integer >= 1, got 0"),
    (["train", "TRAIN", "--levels", "-1"], "--levels: expected an integer >= 0, got -1"),
    (["label", "TEST", "--calibration-replicates", "-1"],
     "--calibration-replicates: expected an integer >= 1, got -1"),
    (["label", "TEST", "--significance", "nan"],
     "--significance: expected a number in (0, 1), got nan"),
])
def test_counts_and_levels_are_checked_before_any_work(files, tmp_path, capsys, argv, message):
    _, train, test = files
    argv = [{"TRAIN": str(train), "TEST": str(test)}.get(a, a) for a in argv]
    out = tmp_path / "out.npz"
    with pytest.raises(SystemExit) as exit_:
        main([*argv, *(["--out", str(out)] if argv[0] in ("fit-places", "train") else [])])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()



@pytest.mark.parametrize("command", ["label", "run", "demo"])
def test_negative_particles_exit_2(files, tmp_path, capsys, command):
    """Every command with ``--particles`` refuses a negative count before any work."""
    _, _, test = files
    out = tmp_path / "out"
    argv = {"label": ["label", str(test), "--output", str(out)],
            "run": ["run", str(tmp_path), "--unsupervised", "--out", str(out)],
            "demo": ["demo", "--out", str(out)]}[command]
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--particles", "-1"])
    assert exit_.value.code == 2
    assert "--particles: expected an integer >= 0, got -1" in capsys.readouterr().err
    assert not out.exists()


def test_label_refuses_histograms_of_other_features_than_the_models(files, tmp_path, capsys):
    # 256 SIFT words and CENTRIST 3x3's 256 codes on a two-level pyramid are both 1,024
    # bins wide: only the features fit-places records tell them apart.
    _, train, test = files
    with np.load(train) as data:
        histograms, labels = data["histograms"], data["labels"]
    width = histograms.shape[1]
    made = {"kind": np.array("centrist3"), "levels": np.array(1), "n_words": np.array(width // 4)}
    np.savez(tmp_path / "made.npz", histograms=histograms, labels=labels, **made)
    places = tmp_path / "p.npz"
    assert main(["fit-places", str(tmp_path / "made.npz"), "--replicates", "20", "--out",
                 str(places)]) == 0
    with np.load(test) as data:
        stream = data["histograms"][:50]
    np.savez(tmp_path / "same.npz", histograms=stream, **made)
    np.savez(tmp_path / "sift.npz", histograms=stream, **{**made, "kind": np.array("sift")})
    capsys.readouterr()
    assert main(["label", str(tmp_path / "sift.npz"), "--places", str(places)]) == 2
    words = width // 4
    assert (f"the histograms are {{'kind': 'sift', 'levels': 1, 'n_words': {words}}}, the place "
            "models") in capsys.readouterr().err
    assert main(["label", str(tmp_path / "same.npz"), "--places", str(places)]) == 0
    assert main(["label", str(test), "--places", str(places)]) == 0  # none recorded: width only
