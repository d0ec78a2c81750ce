"""Bad input end to end: clear errors naming the file, nothing half-written, resumable runs."""

from __future__ import annotations

import json
import shutil

import cv2
import numpy as np
import pytest

from pliss.cli import main
from pliss.errors import PlissInputError
from pliss.pipeline import ModelBundle, run_sequence


def test_e2e_train_needs_labels(homes, tmp_path, capsys):
    bare = tmp_path / "bare"
    shutil.copytree(homes["short"], bare)
    (bare / "labels.csv").unlink()
    assert main(["train", str(bare), "--out", str(tmp_path / "m")]) == 2
    assert "labels.csv" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_e2e_train_refuses_a_source_twice_and_the_names_runs_give(homes, tmp_path, capsys):
    # Twice, its frames counted double (and held themselves out with --heldout-null); a
    # category called new-1 met the place a run found of that name (a RUN that could not sum).
    short = str(homes["short"])
    assert main(["train", short, short + "/", "--out", str(tmp_path / "m")]) == 2
    assert f"SEQUENCE: {short}" in capsys.readouterr().err
    renamed = tmp_path / "renamed"
    shutil.copytree(homes["short"], renamed)
    labels = (renamed / "labels.csv").read_text().replace(",kitchen", ",new-1")
    (renamed / "labels.csv").write_text(labels)
    meta = json.loads((renamed / "sequence.json").read_text())
    meta["label_names"] = ["new-1" if n == "kitchen" else n for n in meta["label_names"]]
    (renamed / "sequence.json").write_text(json.dumps(meta))
    assert main(["train", str(renamed), "--out", str(tmp_path / "m")]) == 2
    assert "labels: ['new-1'] name the places a run finds (new-N)" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()
    # Kitchen of one source and kitchen of another trained two places of one room kind.
    capital = tmp_path / "capital"
    shutil.copytree(homes["short"], capital)
    (capital / "labels.csv").write_text(
        (capital / "labels.csv").read_text().replace(",kitchen", ",Kitchen"))
    meta = json.loads((capital / "sequence.json").read_text())
    meta["label_names"] = ["Kitchen" if n == "kitchen" else n for n in meta["label_names"]]
    (capital / "sequence.json").write_text(json.dumps(meta))
    assert main(["train", short, str(capital), "--out", str(tmp_path / "m")]) == 2
    assert (f"labels: 'kitchen' ({short}) and 'Kitchen' ({capital}) differ only in case"
            in capsys.readouterr().err)
    mixed = tmp_path / "mixed"  # both spellings in one Sequence
    shutil.copytree(homes["short"], mixed)
    (mixed / "labels.csv").write_text(
        (mixed / "labels.csv").read_text().replace(",kitchen", ",Kitchen", 1))
    meta = json.loads((mixed / "sequence.json").read_text())
    (mixed / "sequence.json").write_text(json.dumps(
        {**meta, "label_names": [*meta["label_names"], "Kitchen"]}))
    assert main(["train", str(mixed), "--out", str(tmp_path / "m")]) == 2
    assert f"(both in {mixed}) differ only in case" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_e2e_untrained_category_must_label_some_frame(homes, tmp_path, capsys):
    assert main(["train", str(homes["short"]), "--untrained", "office", "--replicates", "20",
                 "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert "--untrained" in err and "office" in err and "corridor" in err  # what there is
    assert not (tmp_path / "m").exists()


def test_e2e_words_without_a_codebook_are_refused(homes, tmp_path, capsys):
    # CENTRIST 3x3's 256 words are fixed; a codebook size would be silently ignored.
    assert main(["train", str(homes["short"]), "--words", "64", "--out", str(tmp_path / "m")]) == 2
    assert "--words: centrist3 learns no codebook" in capsys.readouterr().err
    assert not (tmp_path / "m").exists()


def test_e2e_unreadable_frame_names_file(homes, model, tmp_path, capsys):
    broken = tmp_path / "broken"
    shutil.copytree(homes["short"], broken)
    (broken / "frames" / "000005.png").write_bytes(b"not a png")
    assert main(["run", str(broken), "--unsupervised", "--particles", "10", "--replicates",
                 "20", "--out", str(tmp_path / "run")]) == 2
    assert "000005.png" in capsys.readouterr().err
    small = np.zeros((60, 80, 3), np.uint8)  # a frame of another camera
    assert cv2.imwrite(str(broken / "frames" / "000005.png"), small)
    assert main(["run", str(broken), "--unsupervised", "--particles", "10", "--replicates",
                 "20", "--out", str(tmp_path / "run"), "--overwrite"]) == 2
    err = capsys.readouterr().err
    assert "000005.png" in err and "expected a 160x120 frame" in err and "got 80x60" in err
    # A complete run replaced with --overwrite stays whole when the new one fails (its
    # frames.jsonl was cut to the 5 new frames before the bad one, its posterior deleted).
    kept = tmp_path / "kept"
    assert main(["run", str(homes["short"]), "--model", str(model), "--particles", "10",
                 "--out", str(kept)]) == 0
    before = {p.name: p.read_bytes() for p in kept.iterdir()}
    assert "posterior.npz" in before
    assert main(["run", str(broken), "--model", str(model), "--particles", "10",
                 "--out", str(kept), "--overwrite"]) == 2
    assert "000005.png" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in kept.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".kept")) == []
    assert main(["run", str(homes["short"]), "--model", str(model), "--out", str(kept),
                 "--overwrite", "--resume"]) == 2
    assert "--resume and --overwrite: give one" in capsys.readouterr().err
    # A first frame that cannot be read leaves no RUN to --overwrite or --resume.
    shutil.copy(broken / "frames" / "000005.png", broken / "frames" / "000000.png")
    fresh = tmp_path / "fresh"
    assert main(["run", str(broken), "--model", str(model), "--particles", "10",
                 "--out", str(fresh)]) == 2
    assert "000000.png" in capsys.readouterr().err and not fresh.exists()


def test_e2e_model_folder_checked(tmp_path, capsys):
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "model.json").write_text(json.dumps({"format": "other"}))
    with pytest.raises(PlissInputError, match=r"model\.json"):
        ModelBundle.load(tmp_path / "m")


@pytest.mark.parametrize("change, message", [
    # Each raised a bare ValueError / TypeError, named no file, or (labels) was ignored.
    ({"kind": "surf"}, r"model\.json: field kind: expected one of 'sift'.*got 'surf'"),
    ({"levels": "two"}, r"model\.json: field levels: expected an integer, got 'two'"),
    ({"max_side": 1.5}, r"model\.json: field max_side: expected an integer, got 1.5"),
    ({"version": "one"}, r"model\.json: field 'version': this reader knows versions 1 to 1"),
    ({"meta": [1, 2]}, r"model\.json: field 'meta': expected an object, got \[1, 2\]"),
    ({"labels": ["attic", "cellar"]}, r"model\.json: field 'labels': \['attic', 'cellar'\] "
                                      r"disagree with the place models' names \["),
    ({"levels": 7}, r"model\.json: fields 'kind', 'levels', 'max_side' and 'codebook' make no "
                    r"feature extractor: levels"),
    ({"levels": True}, r"model\.json: field levels: expected an integer, got True"),
    ({"max_side": True}, r"model\.json: field max_side: expected an integer, got True"),
    ({"meta": ""}, r"model\.json: field 'meta': expected an object, got ''"),
])
def test_e2e_model_fields_are_checked_naming_the_file(model, tmp_path, change, message):
    shutil.copytree(model, tmp_path / "m2")
    description = json.loads((tmp_path / "m2" / "model.json").read_text())
    (tmp_path / "m2" / "model.json").write_text(json.dumps({**description, **change}))
    with pytest.raises(PlissInputError, match=message):
        ModelBundle.load(tmp_path / "m2")


def test_e2e_model_that_does_not_match(homes, model, tmp_path, capsys):
    bundle = ModelBundle.load(model)
    other = bundle.places.__class__(names=("attic", "cellar"), alphas=bundle.places.alphas[:2],
                                   alpha0=bundle.places.alpha0)
    run_dir = tmp_path / "run"
    type(bundle)(kind=bundle.kind, levels=bundle.levels, max_side=bundle.max_side,
                 codebook=None, places=other).save(tmp_path / "m3")
    assert main(["run", str(homes["short"]), "--model", str(tmp_path / "m3"), "--particles",
                 "10", "--replicates", "20", "--forget-new-places", "--out", str(run_dir)]) == 0
    assert main(["eval", str(homes["short"]), str(run_dir)]) == 2
    assert "attic" in capsys.readouterr().err
    # Learning teaches the discovered places a run keeps; forgetting them left it nothing.
    assert main(["run", str(homes["short"]), "--unsupervised", "--forget-new-places",
                 "--learn-revisits", "--out", str(tmp_path / "r2")]) == 2
    assert "--learn-revisits: teaches the discovered places a run keeps" in (
        capsys.readouterr().err)
    assert not (tmp_path / "r2").exists()


@pytest.mark.parametrize("option, value, trained", [
    ("--features", "centrist5", "centrist3"), ("--levels", "2", "1")])
def test_e2e_features_other_than_the_models_are_refused(homes, model, tmp_path, capsys,
                                                        option, value, trained):
    # The model's places live in its histograms' space; a run with other features would
    # score them against histograms of another width (or silently use the model's).
    run_dir = tmp_path / "run"
    assert main(["run", str(homes["short"]), "--model", str(model), option, value,
                 "--out", str(run_dir)]) == 2
    assert (f"{option}: the model {model} was trained with {trained}, got {value}"
            in capsys.readouterr().err)
    assert not run_dir.exists()
    assert main(["run", str(homes["short"]), "--model", str(model), option, trained,
                 "--particles", "10", "--forget-new-places", "--out", str(run_dir)]) == 0


def test_e2e_resume_reproduces_the_run(homes, tmp_path, capsys):
    full, cut = tmp_path / "full", tmp_path / "cut"
    options = dict(unsupervised=True, particles=20, replicates=30, seed=3, progress=False,
                   keep_new_places=False)
    run_sequence(homes["short"], full, **options)
    lines = (full / "frames.jsonl").read_text().splitlines()
    cut.mkdir()
    meta = json.loads((full / "run.json").read_text())
    meta["complete"] = False
    # as recorded before they existed
    for setting in ("shared_views", "heldout_null", "model_choice", "likelihood_power",
                    "learn_revisits"):
        del meta["settings"][setting]
    (cut / "run.json").write_text(json.dumps(meta))
    (cut / "frames.jsonl").write_text("\n".join(lines[:30]) + "\n" + lines[30][:17])  # torn
    with pytest.raises(PlissInputError, match="--resume"):
        run_sequence(homes["short"], cut, **options)
    # Runs recorded before it did not learn their places' revisits.
    with pytest.raises(PlissInputError, match=r"other settings \(\['learn_revisits'\]\)"):
        run_sequence(homes["short"], cut, **options, resume=True)
    # Unsupervised runs recorded before it fitted the places they found to 1 frame of alpha0.
    older = tmp_path / "older"
    shutil.copytree(cut, older)
    meta_older = json.loads((older / "run.json").read_text())
    del meta_older["settings"]["new_place_prior_strength"]
    (older / "run.json").write_text(json.dumps(meta_older))
    with pytest.raises(PlissInputError, match=r"other settings \(\['learn_revisits', "
                                              r"'new_place_prior_strength'\]\)"):
        run_sequence(homes["short"], older, **options, resume=True)
    options["learn_revisits"] = False
    with pytest.raises(PlissInputError, match="other settings"):
        run_sequence(homes["short"], cut, **{**options, "seed": 4}, resume=True)
    with pytest.raises(PlissInputError, match=r"other settings \(\['shared_views'\]\)"):
        run_sequence(homes["short"], cut, **options, shared_views=True, resume=True)
    with pytest.raises(PlissInputError,
                       match=r"other settings \(\['new_place_prior_strength'\]\)"):
        run_sequence(homes["short"], cut, **options, found_place_prior=5.0, resume=True)
    with pytest.raises(PlissInputError,
                       match=r"other settings \(\['test_prior_strength'\]\): "
                             r"test_prior_strength recorded 20.0, now 30.0"):
        run_sequence(homes["short"], cut, **options, test_prior_strength=30.0, resume=True)
    # Runs recorded before it tested the filter's own estimate (here 100 frames, not 20).
    oldest = tmp_path / "oldest"
    shutil.copytree(cut, oldest)
    meta_oldest = json.loads((oldest / "run.json").read_text())
    del meta_oldest["settings"]["test_prior_strength"]
    (oldest / "run.json").write_text(json.dumps(meta_oldest))
    with pytest.raises(PlissInputError,
                       match=r"other settings \(\['test_prior_strength'\]\)"):
        run_sequence(homes["short"], oldest, **options, resume=True)
    # Another Sequence is refused before anything is written (run.json kept as it was).
    twin = tmp_path / "twin"
    shutil.copytree(homes["short"], twin)
    meta = json.loads((twin / "sequence.json").read_text())
    (twin / "sequence.json").write_text(json.dumps({**meta, "source": "another recording"}))
    before = (cut / "run.json").read_bytes(), (cut / "frames.jsonl").read_bytes()
    with pytest.raises(PlissInputError, match=r"--resume: the run was made from another "
                                              r"Sequence \(.*short, digest [0-9a-f]{16}; this "
                                              r"one's is [0-9a-f]{16}\)"):
        run_sequence(twin, cut, **options, resume=True)
    assert ((cut / "run.json").read_bytes(), (cut / "frames.jsonl").read_bytes()) == before
    # A copy of the Sequence whose frames differ has its digest (which covers sequence.json
    # only): refused in its replay, and run.json still names the Sequence it named.
    altered = tmp_path / "altered"
    shutil.copytree(homes["short"], altered)
    frames = sorted((altered / "frames").iterdir())
    for path, other in zip(frames, frames[::-1], strict=True):
        shutil.copyfile(homes["short"] / "frames" / other.name, path)
    for run_dir, digest in ((cut, meta_digest := json.loads(before[0])["sequence_digest"]),
                            (tmp_path / "undigested", None)):
        if digest is None:  # a RUN written before RUNs recorded their Sequence's digest
            shutil.copytree(cut, run_dir)
            meta_undigested = json.loads((run_dir / "run.json").read_text())
            del meta_undigested["sequence_digest"]
            (run_dir / "run.json").write_text(json.dumps(meta_undigested))
        with pytest.raises(PlissInputError, match=r"--resume: frame \d+ replays as"):
            run_sequence(altered, run_dir, **options, resume=True)
        kept = json.loads((run_dir / "run.json").read_text())
        assert (kept["sequence"], kept.get("sequence_digest")) == (str(homes["short"]), digest)
    assert meta_digest is not None
    run_sequence(homes["short"], cut, **options, resume=True)
    assert (cut / "frames.jsonl").read_text().splitlines() == lines
    assert json.loads((cut / "run.json").read_text())["complete"] is True


def test_e2e_heldout_null_is_trained_and_asked_for(homes, model, tmp_path, capsys):
    """``pliss train --heldout-null`` stores its thresholds and quantiles (one home held out
    at a time); a run asks for them (here with segments predicted by the places' models), a
    model without them is refused by name, and so is a likelihood power above one."""
    trained = tmp_path / "held"
    assert main(["train", str(homes["train-a"]), str(homes["train-b"]), "--heldout-null",
                 "--replicates", "30", "--out", str(trained)]) == 0
    places = ModelBundle.load(trained).places
    assert places.heldout_quantiles is not None
    assert places.thresholds_hold_for(0.01, 50.0, heldout=True)
    assert ModelBundle.load(trained).meta["heldout_null"] is True
    run_dir = tmp_path / "run"
    assert main(["run", str(homes["short"]), "--model", str(trained), "--heldout-null",
                 "--model-choice", "--likelihood-power", "0.05", "--particles", "10",
                 "--replicates", "20", "--out", str(run_dir)]) == 0
    settings = json.loads((run_dir / "run.json").read_text())["settings"]
    assert settings["heldout_null"] is True and settings["model_choice"] is True
    assert settings["likelihood_power"] == 0.05 and settings["learn_revisits"] is False
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit_:
        main(["run", str(homes["short"]), "--model", str(trained), "--model-choice",
              "--likelihood-power", "2", "--out", str(tmp_path / "too-high")])
    assert exit_.value.code == 2
    assert "--likelihood-power: expected a number in (0, 1], got 2" in capsys.readouterr().err
    assert not (tmp_path / "too-high").exists()
    assert main(["run", str(homes["short"]), "--model", str(model), "--heldout-null",
                 "--particles", "10", "--out", str(tmp_path / "refused")]) == 2
    assert "--heldout-null" in capsys.readouterr().err
    assert not (tmp_path / "refused" / "frames.jsonl").exists()


def test_e2e_outputs_never_replace_other_data(homes, model, tmp_path, capsys):
    """A mistyped --out naming a Sequence (or any folder of another kind) is refused before
    any work, and the folder is left as it was; an earlier output of the same kind is
    replaced."""
    victim = tmp_path / "victim"
    shutil.copytree(homes["short"], victim)
    before = sorted(p.relative_to(victim) for p in victim.rglob("*"))
    run_dir = tmp_path / "run"
    common = ["--particles", "10", "--replicates", "20"]
    for overwrite in ([], ["--overwrite"]):
        assert main(["run", str(homes["short"]), "--model", str(model), *common,
                     "--out", str(victim), *overwrite]) == 2
        assert "holds no run.json" in capsys.readouterr().err
    assert main(["run", str(homes["short"]), "--model", str(model), *common,
                 "--out", str(run_dir)]) == 0
    assert main(["map", str(homes["short"]), str(run_dir), "--out", str(victim)]) == 2
    assert "holds no report.json" in capsys.readouterr().err
    assert main(["train", str(homes["short"]), "--replicates", "20", "--out", str(victim)]) == 2
    assert "holds no model.json" in capsys.readouterr().err
    # Before any work: the output is refused ahead of inputs that would fail later (train and
    # map had computed everything, and simworld generate a whole home, before they refused).
    missing = str(tmp_path / "no-such-sequence")
    for argv, marker in ((["train", missing, "--out", str(victim)], "model.json"),
                         (["map", missing, str(run_dir), "--out", str(victim)], "report.json")):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert f"holds no {marker}" in err and "no-such-sequence" not in err
    from simworld.cli import main as simworld_main

    assert simworld_main(["generate", "--scene", missing, "--no-render", "--out",
                          str(run_dir)]) == 2  # a RUN: not a Sequence to replace
    err = capsys.readouterr().err
    assert "holds no sequence.json" in err and "no-such-sequence" not in err
    assert sorted(p.relative_to(victim) for p in victim.rglob("*")) == before
    assert main(["map", str(homes["short"]), str(run_dir), "--out", str(tmp_path / "m")]) == 0
    assert main(["map", str(homes["short"]), str(run_dir), "--out", str(tmp_path / "m")]) == 0


def test_e2e_run_of_another_sequence_and_damaged_files_are_named(homes, model, tmp_path,
                                                                  capsys):
    """A complete RUN of a shorter Sequence, a non-finite timestamp, and a Sequence array
    file cut short: errors naming the file, exit 2."""
    run_dir = tmp_path / "run"
    assert main(["run", str(homes["short"]), "--model", str(model), "--particles", "10",
                 "--replicates", "20", "--out", str(run_dir)]) == 0
    capsys.readouterr()
    # Another home of as many frames: the same length, so only the digest tells them apart.
    twin = tmp_path / "twin"
    shutil.copytree(homes["short"], twin)
    meta = json.loads((twin / "sequence.json").read_text())
    (twin / "sequence.json").write_text(json.dumps({**meta, "home": {**meta["home"],
                                                                     "name": "another"}}))
    for sequence in (homes["test"], twin):
        for argv in (["eval", str(sequence), str(run_dir)],
                     ["map", str(sequence), str(run_dir), "--out", str(tmp_path / "m")]):
            assert main(argv) == 2
            err = capsys.readouterr().err
            assert "the run was made from another Sequence" in err and str(sequence) in err
            assert str(homes["short"]) in err  # the one it was made from
    assert not (tmp_path / "m").exists()
    # A RUN written before digests were recorded is checked by its frame count.
    older = tmp_path / "older-run"
    shutil.copytree(run_dir, older)
    meta = json.loads((older / "run.json").read_text())
    (older / "run.json").write_text(json.dumps({**meta, "sequence_digest": None}))
    assert main(["eval", str(twin), str(older)]) == 0
    assert main(["eval", str(homes["test"]), str(older)]) == 2
    assert "complete with 80 frames, the Sequence has 240" in capsys.readouterr().err
    # Poses mended after a run keep it readable: they are not part of the digest.
    mended = tmp_path / "mended"
    shutil.copytree(homes["short"], mended)
    poses = (mended / "poses.csv").read_text()
    assert "\n0,0.0," in poses
    (mended / "poses.csv").write_text(poses.replace("\n0,0.0,", "\n0,0.001,", 1))
    assert main(["eval", str(mended), str(run_dir)]) == 0
    capsys.readouterr()
    empty = tmp_path / "empty-run"
    shutil.copytree(run_dir, empty)
    (empty / "frames.jsonl").write_text("")
    assert main(["map", str(homes["short"]), str(empty), "--out", str(tmp_path / "m")]) == 2
    assert f"{empty}: the run holds no frames" in capsys.readouterr().err  # named: the RUN
    damaged = tmp_path / "damaged"
    shutil.copytree(homes["short"], damaged)
    poses = (damaged / "poses.csv").read_text().splitlines()
    fields = poses[3].split(",")
    poses[3] = ",".join([fields[0], "inf", *fields[2:]])
    (damaged / "poses.csv").write_text("\n".join(poses) + "\n")
    assert main(["map", str(damaged), str(run_dir), "--out", str(tmp_path / "m")]) == 2
    assert "poses.csv: line 4, column 't': expected a finite time" in capsys.readouterr().err
    shutil.copy(homes["short"] / "poses.csv", damaged / "poses.csv")
    features = damaged / "features.npz"
    features.write_bytes(features.read_bytes()[:300])
    assert main(["map", str(damaged), str(run_dir), "--sensor", "vslam",
                 "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert "features.npz" in err and "cannot read a Sequence's features.npz" in err


def test_e2e_a_run_another_process_writes_is_refused_before_anything_is_written(
        homes, tmp_path, capsys, lock_holder):
    run_dir = tmp_path / "run"
    holder = lock_holder(run_dir)
    for extra in ([], ["--overwrite"], ["--resume"]):
        assert main(["run", str(homes["short"]), "--unsupervised", "--particles", "10",
                     "--out", str(run_dir), *extra]) == 2
        assert f"another process (pid {holder.pid} on " in capsys.readouterr().err
        assert not run_dir.exists()
    holder.communicate("")
    assert main(["run", str(homes["short"]), "--unsupervised", "--particles", "10",
                 "--replicates", "20", "--out", str(run_dir)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no lock file left


def test_e2e_a_complete_run_is_pointed_at_overwrite_only(homes, tmp_path, capsys):
    run_dir = tmp_path / "run"
    options = ["run", str(homes["short"]), "--unsupervised", "--particles", "10",
               "--replicates", "20", "--out", str(run_dir)]
    assert main(options) == 0
    capsys.readouterr()
    assert main(options) == 2
    err = capsys.readouterr().err
    assert "a complete run is already there; pass --overwrite to run again" in err
    assert "--resume" not in err
