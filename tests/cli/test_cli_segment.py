"""``pliss segment`` end to end: formats, JSON output, and bad input with exit status 2."""

import json

import numpy as np
import pytest

from pliss.cli import main


@pytest.fixture
def steps(tmp_path):
    rng = np.random.default_rng(0)
    data = np.r_[rng.normal(0, 1, 80), rng.normal(6, 1, 80)]
    path = tmp_path / "steps.csv"
    path.write_text("value\n" + "\n".join(f"{v:.6f}" for v in data) + "\n")
    return path, data


def test_csv_json_output(steps, capsys):
    path, _ = steps
    assert main(["segment", str(path), "--json", "--hazard", "100"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n"] == 160
    assert out["changepoints"] == [80]
    assert len(out["cp_probability"]) == len(out["map_run_length"]) == 160
    assert all(0.0 <= p <= 1.0 for p in out["cp_probability"])
    # A capped exact filter (long series): run lengths stop at the cap; segments longer
    # than it are cut into pieces of at most the cap, the true change kept.
    for cap, found in ((100, [80]), (40, [40, 80, 120])):
        assert main(["segment", str(path), "--json", "--hazard", "100",
                     "--max-run-length", str(cap)]) == 0
        capped = json.loads(capsys.readouterr().out)
        assert capped["changepoints"] == found and max(capped["map_run_length"]) <= cap


def test_npy_npz_and_particles(tmp_path, steps, capsys):
    _, data = steps
    np.save(tmp_path / "s.npy", data)
    np.savez(tmp_path / "s.npz", data=data[:, None])
    for name in ("s.npy", "s.npz"):
        assert main(["segment", str(tmp_path / name), "--json", "--method", "particles",
                     "--particles", "30", "--seed", "4"]) == 0
        assert json.loads(capsys.readouterr().out)["changepoints"] == [80]


def test_counts_with_dcm_and_output_file(tmp_path, capsys):
    rng = np.random.default_rng(1)
    counts = np.r_[rng.multinomial(100, [0.7, 0.1, 0.1, 0.1], 40),
                   rng.multinomial(100, [0.1, 0.1, 0.1, 0.7], 40)]
    np.save(tmp_path / "c.npy", counts)
    out = tmp_path / "out.csv"
    assert main(["segment", str(tmp_path / "c.npy"), "--model", "dcm", "--prior", "alpha0=0.5",
                 "--output", str(out)]) == 0
    rows = out.read_text().splitlines()
    assert rows[0] == "t,cp_probability,map_run_length,changepoint"
    assert [int(r.split(",")[0]) for r in rows[1:] if r.endswith(",1")] == [40]
    assert "1 change points: 40" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("content", "args", "message"),
    [
        ("1\nnan\n3\n", [], "line 2, column 0: expected a finite number, got nan"),
        ("t,x\n\n0,1\n1,inf\n", [], "line 4, column 1: expected a finite number, got inf"),
        ("1\ninf\n", [], "expected a finite number"),
        ("", [], "empty"),
        ("a,b\n1,2\n3\n", [], "line 3: expected 2 columns, got 1"),
        ("1\nx\n", [], "line 2: expected a number, got 'x'"),
        ("1,2\n-1,3\n", ["--model", "dcm"], "sample 1 (counted from 0): expected non-negative "
                                            "values, got -1.0 at index (0,) (model 'dcm' needs "
                                            "counts)"),
        ("1.5,2\n", ["--model", "dirichlet-multinomial"], "whole-number"),
        ("1\n2\n", ["--prior", "gamma=1"], "--prior"),
        ("1,2\n3,4\n", ["--model", "dirichlet-multinomial", "--prior", "alpha0=nope.npy"],
         "--prior alpha0: cannot read nope.npy as .npy"),
        # These ran to NaN probabilities, wrapped counts, a traceback or ignored an option.
        ("1e300\n-1e300\n", [], "sample 0, column 0: expected a magnitude of at most 1e+150 "
                                "(the Gaussian model and --standardize square the values), "
                                "got 1e+300"),
        ("1e300,1\n", ["--model", "dcm"], "sample 0 (counted from 0): expected counts of at "
                                          "most 2^53, got 1e+300"),
        ("1\n2\n", ["--prior", "mu0=1e300"], "--prior mu0: expected a finite number of "
                                              "magnitude at most 1e+150, got '1e300'"),
        ("1\n2\n", ["--prior", "mu0=nan"], "--prior mu0: expected a finite number"),
        ("1\n2\n", ["--prior", "kappa0=1", "--prior", "kappa0=2"],
         "--prior kappa0: given twice"),
        ("1,2\n3,4\n", ["--model", "dcm", "--prior", "alpha0=A.npy"],
         "--prior alpha0: expected 2 values (one per column of the series), got shape (10,)"),
        ("1\n2\n", ["--particles", "5"], "--particles: read by --method particles only"),
        ("1\n2\n", ["--seed", "3"], "--seed: read by --method particles only"),
        ("1\n2\n", ["--method", "particles", "--max-run-length", "9"],
         "--max-run-length: read by --method exact only"),
        ("1,2\n3,4\n", ["--model", "dcm", "--standardize"], "--standardize: rescales a "
                                                          "gaussian series"),
        ("1\n2\n", ["--output", ""], "--output: expected a path, got ''"),
        ("1\n2\n", ["--output", "OUT.png"], "--output: writes JSON (a name ending .json) or "
                                        "else CSV, not '.png'"),
    ],
)
def test_bad_input_exits_2_with_a_clear_message(tmp_path, capsys, content, args, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    np.save(tmp_path / "A.npy", np.ones(10))
    args = [a.replace("A.npy", str(tmp_path / "A.npy")).replace("OUT", str(tmp_path / "o"))
            for a in args]
    assert main(["segment", str(path), *args]) == 2
    err = capsys.readouterr().err
    assert message in err
    if not {"--prior", "--particles", "--seed", "--standardize", "--output",
            "--max-run-length"} & set(args):
        assert str(path) in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["A.npy", "bad.csv"]


def test_an_output_that_cannot_be_written_is_named_before_the_work(tmp_path, capsys,
                                                                   monkeypatch):
    import pliss.cli.segment as command

    path = tmp_path / "s.csv"
    path.write_text("1\n2\n")

    def never(*args, **kwargs):
        raise AssertionError("segmented before its output was checked")

    monkeypatch.setattr(command, "segment", never)
    for out in ("/proc/pliss-x.csv", "/proc/pliss-new/x.csv"):
        assert main(["segment", str(path), "--output", out]) == 2
        assert f"{out}: cannot write a file in its folder" in capsys.readouterr().err
    monkeypatch.undo()
    assert main(["segment", str(tmp_path)]) == 2
    assert "is a folder; expected a series file" in capsys.readouterr().err


def test_missing_file_and_unknown_option(tmp_path, capsys):
    assert main(["segment", str(tmp_path / "nope.csv")]) == 2
    assert "no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["segment", str(tmp_path / "x.csv"), "--no-such-option"])
    assert exc.value.code == 2


def test_wrong_dimensionality(tmp_path, capsys):
    np.save(tmp_path / "cube.npy", np.zeros((3, 2, 2)))
    assert main(["segment", str(tmp_path / "cube.npy")]) == 2
    assert "expected shape (T,) or (T, D)" in capsys.readouterr().err


def test_a_non_finite_array_value_names_its_sample(tmp_path, capsys):
    # An array file has no lines: the sample (row) and column are named instead.
    np.save(tmp_path / "series.npy", np.array([[0.0, 1.0], [2.0, np.nan]]))
    assert main(["segment", str(tmp_path / "series.npy")]) == 2
    assert "series.npy: sample 1, column 1: expected a finite number, got nan" in (
        capsys.readouterr().err)


def test_dotted_names_and_large_standardized_values_still_run(tmp_path, steps, capsys):
    # A name whose last dot is no format writes CSV; values of 1e140 standardize (their
    # squares are finite).
    path, data = steps
    assert main(["segment", str(path), "--hazard", "100", "--output",
                 str(tmp_path / "seg_h2.5")]) == 0
    assert (tmp_path / "seg_h2.5").read_text().startswith("t,cp_probability")
    big = tmp_path / "big.csv"
    big.write_text("\n".join(f"{v * 1e140:.9e}" for v in data) + "\n")
    capsys.readouterr()
    assert main(["segment", str(big), "--standardize", "--hazard", "100", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["changepoints"] == [80]
