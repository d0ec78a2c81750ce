"""The map paper's laser experiment in small: PLISS trained on two generated lab floors labels
the Albert-B-like floor it never saw, and its laser map must stay accurate."""

from __future__ import annotations

import json

import pytest

from pliss.cli import main
from pliss.io.run import read_run

# Measured (2026-12-24, 160x120, easy preset, 1,400 frames): map 89.7 % with the CRF, 89.3 %
# without, trajectory baseline 0.4 % over 106,990 viewed cells (corridor 94.3 %, lab 96.9 %,
# printer room 0 %); PLISS's frames 49.0 % (lab 83.9 %, corridor 31.8 %: most of the long
# corridor's frames are found new and left off the map). The paper: 95.5 / 92.8 %, PLISS
# 91.3 %. With --heldout-null (train and run): frames 86.0 %, map 89.0 %.
# The seeds fix the building's rendering: at 320x240 other renderings map 88.8-94.4 % online
# (benchmarks/RESULTS.md), so the thresholds guard this rendering against regressions; they
# are not a claim about every lab floor.
MIN_MAP_ACCURACY = 0.86
MIN_LAB_CELLS = 0.93
MIN_LAB_FRAMES = 0.78
MIN_WEIGHED_MAP_ACCURACY = 0.89  # with --range-power 2 (below)
MIN_WEIGHED_LAB_CELLS = 0.95
MIN_REGION_MAP_ACCURACY = 0.92  # with --by-region (below)


@pytest.fixture(scope="module")
def lab_run(lab_floor, tmp_path_factory):
    out = tmp_path_factory.mktemp("lab-run")
    model, run_dir, map_dir = out / "model", out / "run", out / "map"
    assert main(["train", str(lab_floor["train-a"]), str(lab_floor["train-b"]), "--features",
                 "centrist3", "--every", "3", "--replicates", "100", "--seed", "0",
                 "--out", str(model)]) == 0
    assert main(["run", str(lab_floor["test"]), "--model", str(model), "--particles", "50",
                 "--replicates", "100", "--out", str(run_dir)]) == 0
    drops = [a for n in read_run(run_dir).label_names if n.startswith("new-")
             for a in ("--drop-label", n)]
    assert main(["map", str(lab_floor["test"]), str(run_dir), "--sensor", "laser",
                 "--out", str(map_dir), *drops]) == 0
    return run_dir, map_dir


def test_e2e_lab_floor_map_from_other_buildings(lab_floor, lab_run, capsys):
    run_dir, map_dir = lab_run
    capsys.readouterr()
    assert main(["eval", str(lab_floor["test"]), str(run_dir), str(map_dir), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    scores = report["map"]
    assert scores["accuracy"] >= MIN_MAP_ACCURACY, scores
    assert scores["accuracy"] >= scores["accuracy_no_crf"], scores  # the CRF never worse
    assert scores["accuracy_no_crf"] >= MIN_MAP_ACCURACY - 0.01, scores  # measured 89.3 %
    assert scores["trajectory_baseline"] < 0.1, scores  # the trajectory alone labels little
    assert scores["per_class"]["lab"] >= MIN_LAB_CELLS, scores
    assert report["per_category"]["lab"] >= MIN_LAB_FRAMES, report["per_category"]


def map_again(lab_floor, lab_run, out, options, capsys):
    """The lab run mapped again with ``options`` into ``out``: its ``pliss eval`` map scores
    and the first map's (``map``, as ``--json`` prints it)."""
    run_dir, map_dir = lab_run
    drops = [a for n in read_run(run_dir).label_names if n.startswith("new-")
             for a in ("--drop-label", n)]
    assert main(["map", str(lab_floor["test"]), str(run_dir), "--sensor", "laser", *options,
                 "--out", str(out), *drops]) == 0
    scores = []
    for mapdir in (out, map_dir):
        capsys.readouterr()
        assert main(["eval", str(lab_floor["test"]), str(run_dir), str(mapdir), "--json"]) == 0
        scores.append(json.loads(capsys.readouterr().out)["map"])
    return scores


def test_e2e_lab_floor_range_weights(lab_floor, lab_run, tmp_path, capsys):
    # The same run mapped with each viewed cell weighed by its range (pliss map
    # --range-power 2): the rooms are painted by the frames inside them rather than by the
    # frames looking in through their doors. Measured (2026-12-24): 91.2 % with the CRF,
    # 90.8 % without (89.7 / 89.3 % unweighted), corridor cells 98.4 %, lab 97.9 %.
    weighed = tmp_path / "map-weighed"
    scores, plain = map_again(lab_floor, lab_run, weighed, ["--range-power", "2"], capsys)
    assert json.loads((weighed / "report.json").read_text())["range_power"] == 2.0
    assert scores["cells_viewed"] == plain["cells_viewed"]  # the same cells, weighed
    assert scores["accuracy"] >= MIN_WEIGHED_MAP_ACCURACY, scores
    assert scores["accuracy"] > plain["accuracy"], (scores, plain)
    assert scores["accuracy"] >= scores["accuracy_no_crf"], scores
    assert scores["per_class"]["lab"] >= MIN_WEIGHED_LAB_CELLS, scores


def test_e2e_lab_floor_read_by_region(lab_floor, lab_run, tmp_path, capsys):
    # The same run's map read by the map's regions (pliss map --by-region): each room split
    # off at its doors takes the label most of its viewed cells have after the CRF.
    # Measured (2026-12-25): 93.1 % against 89.7 % cell by cell; corridor and lab cells 100 %,
    # the printer room 0 % either way (PLISS labels none of its frames so).
    scores, plain = map_again(lab_floor, lab_run, tmp_path / "map-regions", ["--by-region"],
                              capsys)
    assert scores["by_region"] and not plain["by_region"]
    assert scores["cells_viewed"] == plain["cells_viewed"]
    assert scores["accuracy_no_crf"] == plain["accuracy_no_crf"]  # the same accumulation
    assert scores["accuracy"] >= MIN_REGION_MAP_ACCURACY, scores
    assert scores["accuracy"] > plain["accuracy"] + 0.02, (scores, plain)
    assert min(scores["per_class"]["lab"], scores["per_class"]["corridor"]) >= 0.99, scores
