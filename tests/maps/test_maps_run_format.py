"""The RUN format: round trip, labels created on the way, torn lines, bad input."""

import json
import os

import numpy as np
import pytest

from pliss.errors import PlissInputError
from pliss.io.run import RunWriter, read_run

PROC_FDS = pytest.mark.skipif(not os.path.isdir("/proc/self/fd"),
                              reason="reads which file a descriptor names from /proc (Linux)")


def frame(k, label, distribution, **extra):
    return {"frame": k, "t": 0.1 * k, "label": label, "p_label": max(distribution.values()),
            "cp_probability": 0.01, "map_run_length": k, "new_place": False,
            "distribution": distribution, **extra}


def test_round_trip_with_a_label_created_during_the_run(tmp_path):
    path = tmp_path / "run"
    with RunWriter(path, label_names=["kitchen", "office"], sequence="seq",
                   settings={"hazard": 0.01}) as run:
        assert json.loads((path / "run.json").read_text())["complete"] is False
        run.write(frame(0, "kitchen", {"kitchen": 0.75, "office": 0.25}))
        run.add_label("new-1")
        run.write(frame(1, "new-1", {"kitchen": 0.1, "office": 0.1, "new-1": np.float64(0.8)},
                        new_place=True))
    got = read_run(path)
    assert got.label_names == ("kitchen", "office", "new-1")
    np.testing.assert_allclose(got.probabilities, [[0.75, 0.25, 0.0], [0.1, 0.1, 0.8]])
    np.testing.assert_array_equal(got.frames, [0, 1])
    assert list(got.labels) == ["kitchen", "new-1"]
    assert got.new_place.tolist() == [False, True]
    assert got.complete and got.torn_lines == 0
    meta = json.loads((path / "run.json").read_text())
    assert meta["sequence"] == "seq" and meta["settings"] == {"hazard": 0.01}


def test_interrupted_run_keeps_its_frames_and_ignores_a_torn_line(tmp_path):
    path = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt), RunWriter(path, label_names=["a", "b"]) as run:
        run.write(frame(0, "a", {"a": 1.0, "b": 0.0}))
        raise KeyboardInterrupt
    with (path / "frames.jsonl").open("a") as handle:
        handle.write('{"frame": 1, "lab')
    with pytest.warns(UserWarning, match="torn last line"):
        got = read_run(path)
    assert not got.complete and got.torn_lines == 1 and len(got.frames) == 1
    # The digest covers the lines read: the torn one aside, any other change shows.
    lines = (path / "frames.jsonl").read_text().split("\n")
    (path / "frames.jsonl").write_text(lines[0] + "\n")
    assert read_run(path).digest == got.digest and len(got.digest) == 16
    (path / "frames.jsonl").write_text(lines[0].replace("1.0", "1.00") + "\n")
    assert read_run(path).digest != got.digest


def test_the_writer_takes_frames_in_order_only(tmp_path):
    with RunWriter(tmp_path / "run", label_names=["a", "b"]) as run:
        run.write(frame(0, "a", {"a": 1.0, "b": 0.0}))
        for wrong in (2, 0, "1", True):
            with pytest.raises(PlissInputError, match=rf"frame {wrong!r}, expected 1 \(one per "):
                run.write(frame(wrong, "a", {"a": 1.0, "b": 0.0}) if wrong != "1" else
                          {**frame(1, "a", {"a": 1.0, "b": 0.0}), "frame": wrong})
        run.write(frame(np.int64(1), "a", {"a": 1.0, "b": 0.0}))
    assert read_run(tmp_path / "run").frames.tolist() == [0, 1]


def test_bad_runs_are_rejected(tmp_path):
    with pytest.raises(PlissInputError, match="not a RUN folder"):
        read_run(tmp_path)
    path = tmp_path / "run"
    with RunWriter(path, label_names=["a", "b"]) as run:
        with pytest.raises(PlissInputError, match="unknown label"):
            run.write(frame(0, "c", {"c": 1.0}))
        with pytest.raises(PlissInputError, match=r"frame 0: distribution sums to 0\.9"):
            run.write(frame(0, "a", {"a": 0.7, "b": 0.2}))
        run.write(frame(0, "a", {"a": 0.7, "b": 0.3}))
    lines = (path / "frames.jsonl").read_text().replace("0.3", "0.2")
    (path / "frames.jsonl").write_text(lines)
    with pytest.raises(PlissInputError, match=r"frame 0\): distribution sums to 0.9"):
        read_run(path)
    with pytest.raises(PlissInputError, match="unique"):
        RunWriter(path, label_names=["a", "a"])


@pytest.mark.parametrize("frames, line, got", [
    ([0, 2, 3], 2, "2"), ([0, 1, 1], 3, "1"), ([1, 2], 1, "1"), ([0, 1], 2, "'1'")])
def test_a_gap_or_reordering_of_frames_names_its_line(tmp_path, frames, line, got):
    # Row k is frame k wherever a RUN is read (eval, map): a gap would shift every label.
    path = tmp_path / "run"
    with RunWriter(path, label_names=["a", "b"]) as run:
        for k in range(len(frames)):
            run.write(frame(k, "a", {"a": 1.0, "b": 0.0}))
    lines = (path / "frames.jsonl").read_text().splitlines()
    as_text = got == "'1'"  # frame 1 written as text
    lines = [json.dumps({**json.loads(line), "frame": str(k) if as_text and k == 1 else k})
             for line, k in zip(lines, frames, strict=True)]
    (path / "frames.jsonl").write_text("\n".join(lines) + "\n")
    with pytest.raises(PlissInputError, match=rf"frames\.jsonl: line {line}: frame {got}, "
                                              rf"expected {line - 1} \(one line per frame"):
        read_run(path)


def test_optional_fields_may_be_null_and_are_checked_when_given(tmp_path):
    """The format: every field but frame, label and distribution may be missing or null."""
    path = tmp_path / "run"
    with RunWriter(path, label_names=["a", "b"]) as run:
        run.write(frame(0, "a", {"a": 1.0, "b": 0.0}))
        run.write(frame(1, "b", {"a": 0.0, "b": 1.0}))
    lines = [json.loads(line) for line in (path / "frames.jsonl").read_text().splitlines()]
    lines[0].update(forgotten=None, p_label=None, new_place=None, map_run_length=None)
    lines[1].update(forgotten=["a"])
    lines[1].pop("p_label", None)

    def rewrite(rows):
        (path / "frames.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))

    rewrite(lines)
    got = read_run(path)
    assert got.forgotten == {"a": 1}
    assert np.isnan(got.p_label).all() and got.map_run_length[0] == -1 and not got.new_place[0]
    for field, value, expected in (("forgotten", "a", "a list of label names or null"),
                                   ("forgotten", [1], "a list of label names or null"),
                                   ("p_label", "0.5", "a number or null"),
                                   ("map_run_length", True, "a number or null"),
                                   ("new_place", 1, "true or false or null")):
        bad = [dict(r) for r in lines]
        bad[1][field] = value
        rewrite(bad)
        with pytest.raises(PlissInputError,
                           match=rf"frames\.jsonl: line 2: field '{field}': expected {expected}"):
            read_run(path)


def test_a_run_written_anew_drops_the_old_posterior_until_it_completes(tmp_path):
    # An interrupted --overwrite must not leave the replaced run's segmentation beside its
    # frames (pliss map --by-segments and pliss eval read it).
    path = tmp_path / "run"
    with RunWriter(path, label_names=["a"]) as run:
        run.write(frame(0, "a", {"a": 1.0}))
    np.savez(path / "posterior.npz", changepoints=np.array([5]))
    with pytest.raises(KeyboardInterrupt), RunWriter(path, label_names=["a"]) as run:
        run.write(frame(0, "a", {"a": 1.0}))
        raise KeyboardInterrupt
    assert not (path / "posterior.npz").exists()
    assert not read_run(path).complete


def test_a_frame_label_must_be_one_of_the_runs(tmp_path):
    path = tmp_path / "run"
    with RunWriter(path, label_names=["a", "b"]) as run:
        run.write(frame(0, "a", {"a": 1.0, "b": 0.0}))
    text = (path / "frames.jsonl").read_text()
    (path / "frames.jsonl").write_text(text.replace('"label": "a"', '"label": "attic"'))
    with pytest.raises(PlissInputError, match=r"frames\.jsonl: line 1: label 'attic' is not in "
                                              r"run\.json label_names \['a', 'b'\]"):
        read_run(path)
    (path / "frames.jsonl").write_text(text.replace('"distribution": {"a": 1.0, "b": 0.0}',
                                                    '"distribution": [1.0, 0.0]'))
    with pytest.raises(PlissInputError, match="field 'distribution': expected an object"):
        read_run(path)


def test_a_resume_keeps_every_recorded_frame_until_they_are_all_written_back(tmp_path):
    path = tmp_path / "run"
    records = [frame(0, "a", {"a": 1.0}), frame(1, "new-1", {"a": 0.2, "new-1": 0.8}),
               frame(2, "new-1", {"a": 0.1, "new-1": 0.9})]
    with pytest.raises(KeyboardInterrupt), RunWriter(path, label_names=["a"]) as run:
        run.write(records[0])
        run.add_label("new-1")
        for record in records[1:]:
            run.write(record)
        raise KeyboardInterrupt
    recorded = (path / "frames.jsonl").read_text()
    (path / ".posterior.ab12cd34.tmp.npz").write_bytes(b"")  # what a hard kill left
    # A resume interrupted while writing the records back (the third is refused here, as a
    # kill would stop it) leaves the recorded frames as they were, and nothing beside them.
    broken = [*records[:2], {**records[2], "frame": 5}]
    with pytest.raises(PlissInputError, match="frame 5, expected 2"):
        with RunWriter(path, label_names=["a"], kept=broken):
            raise AssertionError("not reached")
    assert (path / "frames.jsonl").read_text() == recorded
    assert sorted(p.name for p in path.iterdir()) == ["frames.jsonl", "run.json"]
    with RunWriter(path, label_names=["a"], kept=records) as run:
        assert (path / "frames.jsonl").read_text() == recorded
        assert run.label_names == ["a", "new-1"]  # the kept frames' labels, registered
        run.write(frame(3, "a", {"a": 0.6, "new-1": 0.4}))
    got = read_run(path)
    assert got.complete and got.frames.tolist() == [0, 1, 2, 3]
    assert got.label_names == ("a", "new-1")


def test_a_full_disk_names_the_frames_file_and_a_resume_keeps_its_mode(tmp_path):
    import errno
    import os
    import stat

    path = tmp_path / "run"

    class Full:  # a handle whose disk is full: the line stays buffered for close()
        def write(self, _):
            pass

        def flush(self):
            raise OSError(errno.ENOSPC, "No space left on device")

        close = flush

    with pytest.raises(PlissInputError, match=r"frames\.jsonl: could not be written: No space"):
        with RunWriter(path, label_names=["a"]) as run:
            run._handle.close()
            run._handle = Full()
            run.write(frame(0, "a", {"a": 1.0}))
    assert json.loads((path / "run.json").read_text())["complete"] is False
    for mode in (0o640, 0o444):  # read-only too: set once the new file is open to append
        os.chmod(path / "frames.jsonl", mode)
        with RunWriter(path, label_names=["a"], kept=[]) as run:
            run.write(frame(0, "a", {"a": 1.0}))
        assert stat.S_IMODE((path / "frames.jsonl").stat().st_mode) == mode
        assert read_run(path).frames.tolist() == [0]


def test_a_run_is_not_written_into_a_folder_of_other_data(tmp_path):
    folder = tmp_path / "results"
    folder.mkdir()
    (folder / "mydata.txt").write_text("x")
    (folder / ".notes.12345678.tmp").write_text("y")  # named as a hard kill's leftover
    with pytest.raises(PlissInputError, match=r"holds no run\.json is already there"):
        with RunWriter(folder, label_names=["a"]):
            pass
    assert sorted(p.name for p in folder.iterdir()) == [".notes.12345678.tmp", "mydata.txt"]
    empty = tmp_path / "empty"
    empty.mkdir()
    with RunWriter(empty, label_names=["a"]) as writer:  # an empty folder, or a RUN, is fine
        writer.write(frame(0, "a", {"a": 1.0}))
    with RunWriter(empty, label_names=["a"]):
        pass


@PROC_FDS
def test_frames_reach_the_disk_before_they_replace_the_old_or_the_run_says_complete(
        tmp_path, monkeypatch):
    import os

    path = tmp_path / "run"
    records = [frame(0, "a", {"a": 1.0}), frame(1, "a", {"a": 1.0})]
    with RunWriter(path, label_names=["a"]) as run:
        run.write(records[0])
    log, fsync, replace = [], os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: log.append(
        ("sync", os.path.realpath(f"/proc/self/fd/{fd}"))) or fsync(fd))
    monkeypatch.setattr(os, "replace", lambda a, b: log.append(
        ("rename", os.path.realpath(a), os.path.realpath(b))) or replace(a, b))
    frames, meta = str(path / "frames.jsonl"), str(path / "run.json")
    with RunWriter(path, label_names=["a"], kept=records[:1]) as run:  # a resume
        i = next(i for i, entry in enumerate(log) if entry[0] == "rename" and entry[2] == frames)
        assert log[i - 1] == ("sync", log[i][1])  # the kept frames, before they replace the old
        assert log[i + 1] == ("sync", str(path))
        del log[:]
        run.write(records[1])
    completed = max(i for i, entry in enumerate(log) if entry[0] == "rename" and entry[2] == meta)
    assert ("sync", frames) in log[:completed]
    assert read_run(path).complete


@PROC_FDS
def test_no_file_is_renamed_while_it_is_open(tmp_path, monkeypatch):
    # Windows renames no file a process holds open: the run's own frames file included.
    import os

    replace = os.replace

    def windows_replace(src, dst):
        held = {os.path.realpath(f"/proc/self/fd/{fd}") for fd in os.listdir("/proc/self/fd")}
        if os.path.realpath(src) in held or os.path.realpath(dst) in held:
            raise PermissionError(13, "The process cannot access the file", str(src))
        replace(src, dst)

    monkeypatch.setattr(os, "replace", windows_replace)
    path = tmp_path / "run"
    records = [frame(0, "a", {"a": 1.0}), frame(1, "a", {"a": 1.0})]
    with RunWriter(path, label_names=["a"]) as run:
        run.write(records[0])
    with RunWriter(path, label_names=["a"], kept=records[:1]) as run:  # a resume
        run.add_label("b")
        run.write(records[1])
    got = read_run(path)
    assert got.complete and got.frames.tolist() == [0, 1] and got.label_names == ("a", "b")


def test_a_reader_between_a_new_label_and_its_frame_reads_both(tmp_path, monkeypatch):
    # A live run writes run.json with a new label just before the frame naming it; a reader
    # that read run.json before it and frames.jsonl after reads run.json again.
    import pliss.io.run as module

    path = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt), RunWriter(path, label_names=["a"]) as run:
        run.write(frame(0, "a", {"a": 1.0}))
        run.add_label("new-1")
        run.write(frame(1, "new-1", {"a": 0.2, "new-1": 0.8}))
        raise KeyboardInterrupt
    current = (path / "run.json").read_text()
    reads = []
    read_text = module.read_text

    def racing(file):
        reads.append(file)
        if str(file).endswith("run.json") and len(reads) == 1:
            return json.dumps({**json.loads(current), "label_names": ["a"]})
        return read_text(file)

    monkeypatch.setattr(module, "read_text", racing)
    got = read_run(path)
    assert len(reads) == 3 and got.label_names == ("a", "new-1") and got.frames.tolist() == [0, 1]
    np.testing.assert_allclose(got.probabilities, [[1.0, 0.0], [0.2, 0.8]])
    assert not got.complete
    # A label run.json never names is still refused.
    reads.clear()
    (path / "frames.jsonl").write_text((path / "frames.jsonl").read_text().replace(
        "new-1", "new-9"))
    with pytest.raises(PlissInputError, match=r"'new-9' is not in run\.json"):
        read_run(path)


def test_a_run_read_as_it_starts_holds_no_frames_yet(tmp_path):
    # run.json is written first, then the frames file: a live reader may come between them.
    path = tmp_path / "run"
    with RunWriter(path, label_names=["a"]) as run:
        run.write(frame(0, "a", {"a": 1.0}))
    (path / "frames.jsonl").unlink()
    meta = json.loads((path / "run.json").read_text())
    (path / "run.json").write_text(json.dumps({**meta, "complete": False}))
    got = read_run(path)
    assert len(got.frames) == 0 and not got.complete
    with pytest.raises(PlissInputError, match="no frames"):
        got.check_length(3, "seq")
    (path / "run.json").write_text(json.dumps({**meta, "complete": True}))
    with pytest.raises(PlissInputError, match=r"frames\.jsonl"):  # complete: it must be there
        read_run(path)


def test_the_writer_takes_only_names_the_reader_reads(tmp_path):
    with pytest.raises(PlissInputError, match=r"label_names: the name 'a.*' holds the control"):
        RunWriter(tmp_path / "run", label_names=["a\x1b[2J"])
    with RunWriter(tmp_path / "run", label_names=["a"]) as run:
        with pytest.raises(PlissInputError, match="add_label: a name of 300 characters"):
            run.add_label("n" * 300)
        run.write(frame(0, "a", {"a": 1.0}))
    assert read_run(tmp_path / "run").label_names == ("a",)
