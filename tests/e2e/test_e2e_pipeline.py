"""Train on two homes, run on a third, map, evaluate: accuracy must not regress."""

from __future__ import annotations

import json

import cv2
import numpy as np
import pytest

from pliss.cli import main
from pliss.cli.eval import evaluate
from pliss.io.run import read_run
from pliss.pipeline import ModelBundle

# Measured on these homes (2026-12-15, easy preset with a signature family per category):
# categorization 52.1 % (living room 89.8 %, bathroom 52.8 %, corridor 41.6 %, transition
# 27.8 %), change points 3 of 8 found (each door crossing is two changes, into and out of
# `transition`, four frames apart, so one detection per crossing finds at most half) with no
# false positive, map 88.2 % with the CRF, 84.1 % without, baseline 0.4 % (54.6 % and a
# 88.6 % map before a new place needed its last frames rejected too, commit 3238e83). Categorization
# was 75.0 % (map 84.2 %) while the trained models' novelty thresholds were calibrated for a
# less regularised segment estimator than the labeler runs, so the test hardly ever rejected
# them; calibrated for the labeler's own, it finds this home's corridor new (it looks unlike
# the training homes'). On the paper's protocol (corridor untrained, so `transition`):
# 73.3 %, transition 74.2 % (77.5 % and 76.1 % before commit 3238e83).
# The thresholds sit below (above, for false positives) so a regression fails: a guard added
# to the DCM fixed point once broke one place's calibration and dropped categorization to
# 15 %, the proportional thinning of frames (since replaced by a random subsample) gave 46
# false positives here, and the earlier overlapping materials gave 32.5 % and a 66.2 % map.
MIN_CATEGORIZATION = 0.50
MIN_CATEGORIZATION_UNTRAINED = 0.65
MIN_TRANSITION_UNTRAINED = 0.60
MIN_CHANGEPOINT_PERCENT = 25.0
MAX_FALSE_POSITIVES = 4
MIN_MAP_ACCURACY = 0.82
MIN_MAP_ACCURACY_NO_CRF = 0.80
MIN_MAP_ACCURACY_BY_REGION = 0.95  # pliss map --by-region (measured 99.4 %)
# Read by segments (the same run): 71.3 % of frames, map 63.7 % with the CRF. The MAP
# segmentation keeps three changes; its last segment runs 147 frames through the corridor,
# the bathroom and the corridor again and is read as corridor, so the bathroom is lost from
# frames and map alike (online it was 52.8 % of its frames).
MIN_CATEGORIZATION_BY_SEGMENTS = 0.65
MIN_MAP_ACCURACY_BY_SEGMENTS = 0.58
# The places' views with model choice: 60.8 % (living room 100 %, corridor 62.8 %, bathroom
# 27.8 %, transition 5.6 %) against 52.1 % with one DCM per place; 60.4 % before the views
# took their own ratio by leave-one-out likelihood, each frame left out with its Sequence
# (64.6 % left out one by one).
MIN_CATEGORIZATION_VIEWS = 0.56
# Unsupervised, places forgotten (the short home, 3 rooms): measured in the test below.
MIN_UNSUPERVISED_FORGETTING = 0.54
MIN_UNSUPERVISED_PURITY = 0.93
MIN_UNSUPERVISED_BY_SEGMENTS = 0.80


DROP_DISCOVERED = ["--drop-label", "new-*"]  # the map shows the trained categories


@pytest.fixture(scope="module")
def supervised(homes, model, tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    run_dir, map_dir = out / "run", out / "map"
    assert main(["run", str(homes["test"]), "--model", str(model), "--particles", "50",
                 "--replicates", "100", "--forget-new-places", "--out", str(run_dir)]) == 0
    assert main(["map", str(homes["test"]), str(run_dir), "--out", str(map_dir),
                 *DROP_DISCOVERED]) == 0
    return run_dir, map_dir


def test_e2e_bundle_round_trip(model):
    bundle = ModelBundle.load(model)
    assert bundle.kind == "centrist3" and bundle.codebook is None
    assert bundle.places.dim == bundle.extractor().dimension == 1024
    assert "transition" not in bundle.places.names
    assert bundle.places.thresholds is not None  # calibrated at training time


def test_e2e_run_is_complete_and_consistent(homes, supervised):
    run = read_run(supervised[0])
    assert run.complete and len(run.frames) == 240
    np.testing.assert_allclose(run.probabilities.sum(axis=1), 1.0, atol=1e-6)
    assert (run.map_run_length >= 0).all() and (run.map_run_length <= run.frames).all()
    assert np.isfinite(run.cp_probability).all()
    posterior = np.load(supervised[0] / "posterior.npz")["triplets"]
    assert posterior.shape[1] == 3 and set(np.unique(posterior[:, 0])) == set(range(240))


def test_e2e_eval_json_accuracy(homes, supervised, capsys):
    assert main(["eval", str(homes["test"]), str(supervised[0]), str(supervised[1]),
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for key in ("correct", "false_positive", "false_negative", "percent"):
        assert key in report["changepoints"]
    assert report["mode"] == "categorization"
    assert "transition" in report["per_category"]
    assert report["labeling_accuracy"] >= MIN_CATEGORIZATION
    assert report["changepoints"]["percent"] >= MIN_CHANGEPOINT_PERCENT
    assert report["changepoints"]["false_positive"] <= MAX_FALSE_POSITIVES
    m = report["map"]
    assert set(m) >= {"accuracy", "accuracy_no_crf", "trajectory_baseline"}
    assert m["cells_viewed"] > 0
    assert m["accuracy"] >= MIN_MAP_ACCURACY
    # Accumulation alone is right on most viewed cells, and the CRF mends more of them
    # (measured 84.1 -> 88.2 %); the robot's own cells label little (0.5 %).
    assert m["accuracy_no_crf"] >= MIN_MAP_ACCURACY_NO_CRF
    assert m["accuracy"] >= m["accuracy_no_crf"] + 0.02
    assert m["trajectory_baseline"] < 0.1


def test_e2e_report_of_a_run_and_its_map(homes, supervised, tmp_path, capsys):
    """``pliss report``: the demo's section for any RUN: the strip, the map before and after
    the CRF, and the tables of pliss eval, whose --json it writes as metrics.json."""
    run_dir, map_dir = supervised
    out = tmp_path / "report"
    assert main(["report", str(homes["test"]), str(run_dir), str(map_dir), "--out",
                 str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"report.md", "strip.png", "map.png",
                                               "metrics.json"}
    text = (out / "report.md").read_text()
    assert "![strip](strip.png)" in text and "![map](map.png)" in text
    assert "| with CRF |" in text and "categorization" in text
    capsys.readouterr()
    assert main(["eval", str(homes["test"]), str(run_dir), str(map_dir), "--json"]) == 0
    assert json.loads((out / "metrics.json").read_text()) == json.loads(
        capsys.readouterr().out)
    for png in ("strip.png", "map.png"):
        assert cv2.imread(str(out / png)).shape[0] > 300
    # Without a map: the strip and the tables; a folder of something else is refused.
    assert main(["report", str(homes["test"]), str(run_dir), "--out", str(out)]) == 0
    assert not (out / "map.png").exists() and (out / "strip.png").exists()
    assert main(["report", str(homes["test"]), str(run_dir), "--out", str(homes["test"])]) == 2
    assert "report.md" in capsys.readouterr().err
    # A folder holding a report.md beside other work (a demo's) is not replaced.
    demo_like = tmp_path / "demo-like"
    demo_like.mkdir()
    (demo_like / "report.md").write_text("# PLISS demo\n")
    (demo_like / "homes").mkdir()
    assert main(["report", str(homes["test"]), str(run_dir), "--out", str(demo_like)]) == 2
    assert "--out: the folder holds more than a report (homes)" in capsys.readouterr().err
    assert (demo_like / "homes").is_dir()


def test_e2e_report_without_ground_truth(homes, supervised, tmp_path, capsys):
    """A recording without labels (a real one): the report draws the strip and the map
    without ground truth and counts what the run found; nothing is scored."""
    import shutil

    from pliss.eval.runs import online_changepoints

    run_dir, map_dir = supervised
    unlabeled = tmp_path / "unlabeled"
    shutil.copytree(homes["test"], unlabeled,
                    ignore=shutil.ignore_patterns("labels.csv", "label_grid.npz"))
    out = tmp_path / "report"
    assert main(["report", str(unlabeled), str(run_dir), str(map_dir), "--out",
                 str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"report.md", "strip.png", "map.png",
                                               "metrics.json"}
    found = json.loads((out / "metrics.json").read_text())
    run = read_run(run_dir)
    names, counts = np.unique(run.labels, return_counts=True)
    assert found["mode"] == "no ground truth" and found["frames"] == len(run.frames)
    assert found["labels"] == dict(zip(names.tolist(), counts.tolist(), strict=True))
    assert found["changepoints"]["online"] == online_changepoints(run.map_run_length).tolist()
    assert len(found["changepoints"]["segmentation"]) > 0
    m = found["map"]
    assert 0 < sum(m["labels"].values()) <= m["cells_viewed"]
    assert sum(m["labels"].values()) == sum(m["labels_no_crf"].values())
    text = (out / "report.md").read_text()
    assert "No ground truth: nothing is scored" in text and "| with CRF |" not in text
    assert list(found["labels"].values()) == sorted(found["labels"].values(), reverse=True)
    # two panels (accumulated, CRF), not the labeled report's three
    labeled = tmp_path / "labeled"
    assert main(["report", str(homes["test"]), str(run_dir), str(map_dir), "--out",
                 str(labeled)]) == 0
    width = cv2.imread(str(labeled / "map.png")).shape[1]
    assert cv2.imread(str(out / "map.png")).shape[1] < 0.8 * width
    for png in ("strip.png", "map.png"):
        assert cv2.imread(str(out / png)).shape[0] > 300
    capsys.readouterr()
    assert main(["eval", str(unlabeled), str(run_dir)]) == 2  # scoring needs labels
    assert "labels.csv" in capsys.readouterr().err
    # Frame labels without a label grid (an import with --labels): the frames are scored,
    # the map drawn without ground truth and its cells counted.
    no_grid = tmp_path / "no-grid"
    shutil.copytree(homes["test"], no_grid, ignore=shutil.ignore_patterns("label_grid.npz"))
    assert main(["report", str(no_grid), str(run_dir), str(map_dir), "--out",
                 str(tmp_path / "r-no-grid")]) == 0
    scored = json.loads((tmp_path / "r-no-grid" / "metrics.json").read_text())
    assert "map" not in scored and scored["map_cells"] == m
    assert scored["labeling_accuracy"] == evaluate(homes["test"], run_dir)["labeling_accuracy"]
    assert "The map is not scored" in (tmp_path / "r-no-grid" / "report.md").read_text()
    assert cv2.imread(str(tmp_path / "r-no-grid" / "map.png")).shape[1] < 0.8 * width
    # The map must still be the RUN's: a map of true labels is refused here too.
    oracle = tmp_path / "oracle-map"
    assert main(["map", str(homes["test"]), "--oracle-labels", "--out",
                 str(oracle)]) == 0
    assert main(["report", str(unlabeled), str(run_dir), str(oracle), "--out",
                 str(tmp_path / "r2")]) == 2
    assert "--oracle-labels" in capsys.readouterr().err


def test_e2e_run_read_by_segments(homes, supervised, tmp_path, capsys):
    # The finished run read by its MAP segmentation: every frame labeled from its whole
    # segment, for the evaluation and for the map.
    run_dir, map_dir = supervised[0], tmp_path / "map"
    assert main(["map", str(homes["test"]), str(run_dir), "--by-segments", "--out",
                 str(map_dir), *DROP_DISCOVERED]) == 0
    assert json.loads((map_dir / "report.json").read_text())["by_segments"] is True
    capsys.readouterr()
    assert main(["eval", str(homes["test"]), str(run_dir), str(map_dir), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["by_segments"]["labeling_accuracy"] >= MIN_CATEGORIZATION_BY_SEGMENTS
    assert set(report["by_segments"]["per_category"]) == set(report["per_category"])
    assert report["map"]["accuracy"] >= MIN_MAP_ACCURACY_BY_SEGMENTS


def test_e2e_map_read_by_region(homes, supervised, tmp_path, capsys):
    # The run's map read by the map's regions: each room split off at its doors takes one
    # label, the one most of its viewed cells have after the CRF. Measured (2026-12-25):
    # 99.4 % against 88.2 % cell by cell over 13,018 viewed cells, every class 98-100 %.
    run_dir, map_dir = supervised
    regions = tmp_path / "map"
    assert main(["map", str(homes["test"]), str(run_dir), "--by-region", "--out",
                 str(regions), *DROP_DISCOVERED]) == 0
    scores = {}
    for name, mapdir in (("region", regions), ("plain", map_dir)):
        capsys.readouterr()
        assert main(["eval", str(homes["test"]), str(run_dir), str(mapdir), "--json"]) == 0
        scores[name] = json.loads(capsys.readouterr().out)["map"]
    assert scores["region"]["by_region"] and not scores["plain"]["by_region"]
    assert scores["region"]["accuracy_no_crf"] == scores["plain"]["accuracy_no_crf"]
    assert scores["region"]["accuracy"] >= MIN_MAP_ACCURACY_BY_REGION
    assert scores["region"]["accuracy"] > scores["plain"]["accuracy"] + 0.05
    with np.load(regions / "labels.npz") as data:
        labels, found = data["labels"], data["map_regions"]
    for region in np.unique(found[labels >= 0]):
        assert len(np.unique(labels[(found == region) & (labels >= 0)])) == 1


def test_e2e_unsupervised_hungarian(homes, tmp_path):
    run_dir = tmp_path / "run"
    assert main(["run", str(homes["short"]), "--unsupervised", "--particles", "30",
                 "--replicates", "50", "--forget-new-places", "--out", str(run_dir)]) == 0
    report = evaluate(homes["short"], run_dir)
    assert report["mode"] == "unsupervised"
    # Unsupervised, the places found learn their revisits unless told not to.
    assert json.loads((run_dir / "run.json").read_text())["settings"]["learn_revisits"] is True
    matched = list(report["mapping"].values())
    assert len(matched) == len(set(matched))  # one-to-one
    # Places forgotten at their segment's end: each visit is a label of its own, so online
    # one label a room scores about what the largest room's share would (measured 58.8 %
    # against 52.5 %), while read by segments the labels are almost pure (87.5 %, purity
    # 98.8 %, 11 labels for 3 rooms).
    assert report["labeling_accuracy"] >= MIN_UNSUPERVISED_FORGETTING
    assert report["discovered"]["purity"] >= MIN_UNSUPERVISED_PURITY
    assert report["by_segments"]["labeling_accuracy"] >= MIN_UNSUPERVISED_BY_SEGMENTS


def test_e2e_untrained_category_is_found_and_scored_as_transition(homes, tmp_path, capsys):
    # The paper's categorization protocol: a category left untrained (here the corridor) is
    # "any frame not belonging to one of the known labels".
    model, run_dir = tmp_path / "model", tmp_path / "run"
    assert main(["train", str(homes["train-a"]), str(homes["train-b"]), "--untrained",
                 "corridor", "--replicates", "100", "--out", str(model)]) == 0
    assert "corridor" not in ModelBundle.load(model).places.names
    assert main(["run", str(homes["test"]), "--model", str(model), "--particles", "50",
                 "--replicates", "100", "--out", str(run_dir)]) == 0
    capsys.readouterr()
    assert main(["eval", str(homes["test"]), str(run_dir), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["untrained_as_transition"] == ["corridor"]
    assert set(report["per_category"]) <= {"living_room", "kitchen", "bathroom", "transition"}
    # Measured 89.8 % (living room), 47.2 % (bathroom), 74.2 % (transition: the corridor
    # found as a new place, and the doorways).
    assert report["labeling_accuracy"] >= MIN_CATEGORIZATION_UNTRAINED
    assert report["per_category"]["transition"] >= MIN_TRANSITION_UNTRAINED


def test_e2e_places_views(homes, model, tmp_path, capsys):
    """``pliss train --views``: the bundle keeps its training frames, and a run scores the
    frames by each place's views (with model choice, the setting measured best)."""
    viewed, run_dir = tmp_path / "model", tmp_path / "run"
    assert main(["train", str(homes["train-a"]), str(homes["train-b"]), "--views",
                 "--replicates", "100", "--out", str(viewed)]) == 0
    places = ModelBundle.load(viewed).places
    plain = ModelBundle.load(model).places
    assert places.names == plain.names
    assert np.array_equal(np.bincount(places.views.labels), plain.train_counts)
    assert main(["run", str(homes["test"]), "--model", str(viewed), "--particles", "50",
                 "--replicates", "100", "--forget-new-places", "--model-choice",
                 "--likelihood-power", "0.05", "--out", str(run_dir)]) == 0
    capsys.readouterr()
    assert main(["eval", str(homes["test"]), str(run_dir), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["labeling_accuracy"] >= MIN_CATEGORIZATION_VIEWS
