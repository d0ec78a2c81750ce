"""Every measured or counted option is checked when parsed: argparse's error naming it, exit 2."""

import argparse

import pytest

from pliss.cli import main
from pliss.cli.types import finite_number, number_in, positive_number, probability


def test_number_in_takes_finite_numbers_of_its_interval():
    angle = number_in(0.0, 180.0)
    assert angle("90") == 90.0
    for text, message in [("180", r"expected a number in \(0, 180\), got 180"),
                          ("0", r"got 0"), ("nan", "got nan"), ("ninety", "got 'ninety'")]:
        with pytest.raises(argparse.ArgumentTypeError, match=message):
            angle(text)
    closed = number_in(0.0, 1.0, closed_low=True, closed_high=True)
    assert closed("0") == 0.0 and closed("1") == 1.0
    with pytest.raises(argparse.ArgumentTypeError, match=r"in \[0, 1\], got 1.5"):
        closed("1.5")
    assert finite_number("-2.5") == -2.5
    with pytest.raises(argparse.ArgumentTypeError, match="expected a finite number, got inf"):
        finite_number("inf")
    with pytest.raises(argparse.ArgumentTypeError, match="expected a number > 0, got -1"):
        positive_number("-1")
    with pytest.raises(argparse.ArgumentTypeError, match=r"in \(0, 1\), got 1"):
        probability("1")


@pytest.mark.parametrize("argv, message", [
    (["run", "S", "--unsupervised", "--hazard", "0.5"],
     "--hazard: expected a number > 1, got 0.5"),
    (["run", "S", "--unsupervised", "--prior-strength", "0"],
     "--prior-strength: expected a number in [0.001, 1e+06], got 0"),
    # 1e-300 ran, its change-point probabilities all NaN.
    (["run", "S", "--unsupervised", "--prior-strength", "1e-300"],
     "--prior-strength: expected a number in [0.001, 1e+06], got 1e-300"),
    (["run", "S", "--unsupervised", "--test-prior-strength", "1e-300"],
     "--test-prior-strength: expected a number in [0.001, 1e+06], got 1e-300"),
    (["import", "S", "--format", "images", "--frame-rate", "1e-300", "--out", "O"],
     "--frame-rate: expected a number in [0.001, 10000], got 1e-300"),
    (["run", "S", "--unsupervised", "--levels", "-1"],
     "--levels: expected an integer >= 0, got -1"),
    (["run", "S", "--unsupervised", "--seed", "-1"], "--seed: expected an integer >= 0, got -1"),
    (["train", "S", "--seed", "-3"], "--seed: expected an integer >= 0, got -3"),
    (["map", "S", "--oracle-labels", "--seed", "-1"],
     "--seed: expected an integer >= 0, got -1"),
    (["codebook", "D", "--kind", "sift", "--seed", "-1"],
     "--seed: expected an integer >= 0, got -1"),
    (["label", "H", "--new-label-prior", "1.5"],
     "--new-label-prior: expected a number in (0, 1), got 1.5"),
    (["segment", "F", "--hazard", "nan"], "--hazard: expected a number > 1, got nan"),
    (["segment", "F", "--particles", "0"], "--particles: expected an integer >= 1, got 0"),
    (["map", "S", "R", "--time-offset", "inf"],
     "--time-offset: expected a finite number, got inf"),
    (["map", "S", "R", "--max-range", "0"], "--max-range: expected a number > 0, got 0"),
    (["map", "S", "R", "--max-height", "-2"], "--max-height: expected a number > 0, got -2"),
    (["map", "S", "R", "--resolution", "0"], "--resolution: expected a number > 0, got 0"),
    (["map", "S", "R", "--smoothness", "-1"], "--smoothness: expected a number in [0, 1e+06], "
                                               "got -1"),
    (["map", "S", "R", "--smoothness", "1e308"], "--smoothness: expected a number in [0, 1e+06], "
                                                 "got 1e308"),
    (["map", "S", "--oracle-labels", "--noise", "2"],
     "--noise: expected a number in [0, 1], got 2"),
    (["features", "D", "--kind", "centrist3", "--levels", "-1"],
     "--levels: expected an integer >= 0, got -1"),
    (["features", "D", "--kind", "centrist3", "--max-side", "-5"],
     "--max-side: expected an integer >= 0, got -5"),
    (["codebook", "D", "--kind", "sift", "--words", "1"],
     "--words: expected an integer >= 2, got 1"),
    (["codebook", "D", "--kind", "sift", "--descriptors", "0"],
     "--descriptors: expected an integer >= 1, got 0"),
    (["import", "D", "--format", "images", "--frame-rate", "0"],
     "--frame-rate: expected a number in [0.001, 10000], got 0"),
    (["import", "D", "--format", "images", "--frame-rate", "-10"],
     "--frame-rate: expected a number in [0.001, 10000], got -10"),
    (["import", "D", "--format", "images", "--hfov-deg", "200"],
     "--hfov-deg: expected a number in (0, 180), got 200"),
    (["import", "D", "--format", "images", "--stride", "0"],
     "--stride: expected an integer >= 1, got 0"),
    (["import", "D", "--format", "rosbag", "--scan-tolerance", "-0.1"],
     "--scan-tolerance: expected a number >= 0, got -0.1"),
    (["import", "D", "--format", "rosbag", "--max-pose-gap", "-1"],
     "--max-pose-gap: expected a number >= 0, got -1"),
])
def test_bad_numbers_are_refused_when_parsed(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--out" if argv[0] != "label" else "--output", str(out)])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err
    assert not out.exists()

