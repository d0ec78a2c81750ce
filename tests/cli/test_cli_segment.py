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
    ],
)
def test_bad_input_exits_2_with_a_clear_message(tmp_path, capsys, content, args, message):
    path = tmp_path / "bad.csv"
    path.write_text(content)
    assert main(["segment", str(path), *args]) == 2
    err = capsys.readouterr().err
    assert message in err
    if "--prior" not in args:
        assert str(path) in err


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
