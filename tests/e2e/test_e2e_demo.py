"""``pliss demo`` end to end on tiny homes: the report, its homes kept or made again, and the
output folders it refuses."""

from __future__ import annotations

import json

import pytest

from pliss.cli import main
from pliss.errors import PlissInputError
from pliss.io.sequence import Sequence
from pliss.pipeline.demo import demo, generate_home, home_seeds

TINY = {"frames": 60, "width": 48, "height": 36, "particles": 10}


def test_demo_writes_its_report_and_keeps_its_homes(tmp_path):
    out = tmp_path / "demo"
    lines: list[str] = []
    report = demo(out, **TINY, seed=0, log=lines.append)
    text = report.read_text()
    assert "## PLISS supervised on the test home" in text
    assert "## PLISS unsupervised on the test home" in text and "# S in 5, 6, 7" in text
    for name in ("strip-supervised", "map-supervised", "strip-unsupervised", "map-unsupervised"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    metrics = json.loads((out / "metrics-supervised.json").read_text())
    assert 0.0 <= metrics["labeling_accuracy"] <= 1.0 and "map" in metrics
    assert json.loads((out / "demo.json").read_text())["homes"] == {
        "frames": 60, "width": 48, "height": 36}
    home = out / "homes" / "home-7"
    assert Sequence(home).n_frames == 60 and Sequence(home).camera.width == 48
    made = home.stat().st_mtime_ns
    demo(out, **TINY, seed=0, log=lines.append)  # the same homes: kept
    assert home.stat().st_mtime_ns == made
    demo(out, **{**TINY, "frames": 45}, seed=0, log=lines.append)  # made again, not reused
    assert Sequence(home).n_frames == 45

    # Interrupted while its homes are made again, the folder stays and says they are unknown,
    # so the next run makes them again rather than keep short ones.
    def interrupt_homes(line):
        if line.startswith("home"):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        demo(out, **{**TINY, "frames": 30}, log=interrupt_homes)
    assert json.loads((out / "demo.json").read_text()) == {"homes": None}
    demo(out, **TINY, log=lines.append)
    assert Sequence(home).n_frames == 60
    assert home_seeds(1) == (8, 9, 10)  # --seed draws other homes


def test_an_earlier_versions_folder_has_its_whole_tours_made_again(tmp_path, monkeypatch):
    import pliss.pipeline.demo as module

    out = tmp_path / "demo"
    (out / "homes").mkdir(parents=True)
    (out / "report.md").write_text("an earlier version's demo, no demo.json")
    asked = []

    def generate(path, **options):  # records, then stops the demo
        asked.append(options["remake"])
        raise KeyboardInterrupt

    monkeypatch.setattr(module, "generate_home", generate)
    for frames, remake in ((None, True), (60, False)):  # a tour cannot be checked; 60 can
        (out / "demo.json").unlink(missing_ok=True)
        (out / "report.md").write_text("an earlier version's demo, no demo.json")
        with pytest.raises(KeyboardInterrupt):
            demo(out, **{**TINY, "frames": frames}, log=lambda line: None)
        assert asked.pop() is remake
        # Stopped before its report, the demo leaves none describing outputs it replaces.
        assert not (out / "report.md").exists()


@pytest.mark.parametrize(("make", "message"), [
    (lambda p: (p.mkdir(), (p / "notes.txt").write_text("mine")),
     "a folder that holds no demo.json is already there"),
    (lambda p: p.write_text("a file"), "exists and is not a folder"),
])
def test_demo_refuses_a_folder_that_is_not_a_demos(tmp_path, capsys, make, message):
    out = tmp_path / "out"
    make(out)
    before = sorted(p.name for p in tmp_path.rglob("*"))
    assert main(["demo", "--out", str(out), "--frames", "10"]) == 2
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_an_interrupted_demo_leaves_no_folder_it_made(tmp_path, capsys):
    out = tmp_path / "new" / "demo"

    def interrupt(line):
        if line.startswith("trained"):  # Ctrl-C once its homes are written
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        demo(out, **TINY, log=interrupt)
    assert not out.exists()
    assert main(["demo", "--out", ""]) == 2
    assert "--out: expected a folder, got ''" in capsys.readouterr().err


def test_a_failed_simworld_is_named_by_its_own_last_line(tmp_path):
    """The demo runs this interpreter's simworld (``python -m simworld``: no script on PATH
    needed) and says its error, not a tail of its output."""
    with pytest.raises(PlissInputError) as failed:
        generate_home(tmp_path / "home", seed=1, rooms=3, frames=5, width=0, height=10)
    assert str(failed.value) == (f"{tmp_path / 'home'}: simworld generate failed: argument "
                                 "--width: expected an integer >= 1, got 0")
