"""The commands' last line of defence: refused files and SIGTERM end as one line and a code."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from pliss.cli import run_guarded
from pliss.errors import PlissInputError


def test_a_refused_file_is_one_line_naming_it(capsys):
    def unwritable():
        raise PermissionError(13, "Permission denied", "/data/ro/.map.x.tmp")

    assert run_guarded("pliss map", unwritable) == 2
    assert capsys.readouterr().err == ("pliss map: error: /data/ro/.map.x.tmp: Permission "
                                       "denied\n")

    def full():
        raise OSError(28, "No space left on device")

    assert run_guarded("simworld generate", full) == 2
    assert "simworld generate: error: No space left on device" in capsys.readouterr().err

    def bad():
        raise PlissInputError("expected a Sequence", source="x")

    assert run_guarded("pliss run", bad) == 2
    assert capsys.readouterr().err.startswith("pliss run: error: x: expected a Sequence")
    assert run_guarded("pliss run", lambda: None) == 0


def test_a_warning_is_one_line(capsys):
    import warnings

    def torn():
        warnings.warn("run/frames.jsonl: ignoring torn last line 7", stacklevel=2)

    assert run_guarded("pliss eval", torn) == 0
    assert capsys.readouterr().err == ("pliss eval: warning: run/frames.jsonl: ignoring torn "
                                       "last line 7\n")


SLOW_WRITE = """
import sys, time
from pliss.cli import run_guarded
from pliss.io.atomic import atomic_directory

def write():
    with atomic_directory(sys.argv[1]) as tmp:
        (tmp / "part").write_text("half")
        print("writing", flush=True)
        time.sleep(60)

sys.exit(run_guarded("pliss test", write))
"""


def test_sigterm_removes_the_temporary_output_and_exits_143(tmp_path):
    out = tmp_path / "out"
    child = subprocess.Popen([sys.executable, "-c", SLOW_WRITE, str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert child.stdout.readline() == "writing\n"
    time.sleep(0.2)
    child.send_signal(signal.SIGTERM)
    _, err = child.communicate(timeout=30)
    assert child.returncode == 143 and "pliss test: terminated" in err
    assert list(tmp_path.iterdir()) == []  # no .out.*.tmp left, no partial output


def test_a_label_name_the_console_cannot_encode_is_escaped_not_a_traceback(monkeypatch):
    # A Windows code page, or a C locale: the work is done, its summary must print.
    import io

    out = io.TextIOWrapper(io.BytesIO(), encoding="ascii", errors="strict")
    monkeypatch.setattr(sys, "stdout", out)
    assert run_guarded("pliss fit-places", lambda: print("places: k\u00fcche, \u529e\u516c")) == 0
    assert out.errors == "strict"  # set back: an embedding program's stream is its own
    out.flush()
    assert out.buffer.getvalue() == b"places: k\\xfcche, \\u529e\\u516c\n"


def test_an_interrupted_run_says_how_to_continue_it(tmp_path, monkeypatch, capsys):
    import pliss.cli.run as command
    from pliss.cli import main

    def interrupted(sequence, out, **_):
        (tmp_path / "run").mkdir()
        (tmp_path / "run" / "run.json").write_text("{}")
        raise KeyboardInterrupt

    monkeypatch.setattr(command, "run_sequence", interrupted)
    sequence = tmp_path / "seq"
    sequence.mkdir()
    assert main(["run", str(sequence), "--unsupervised", "--out", str(tmp_path / "run")]) == 130
    err = capsys.readouterr().err
    assert "keeps the frames it labeled; run the same command with --resume" in err
    assert err.endswith("pliss run: interrupted\n")


def test_running_out_of_memory_is_one_line(capsys):
    import numpy as np

    def huge():
        np.empty((10**12, 10**6))  # what a file's declared shape can ask for

    assert run_guarded("pliss eval", huge) == 1
    err = capsys.readouterr().err
    assert err.startswith("pliss eval: error: out of memory (Unable to allocate") and "\n" not in \
        err.rstrip("\n")
