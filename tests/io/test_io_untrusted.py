"""Files from elsewhere (a downloaded dataset, a colleague's RUN): a bad one is one error."""

from __future__ import annotations

import json

import pytest

from pliss.errors import PlissInputError
from pliss.io import Sequence
from pliss.io.run import RunWriter, read_run


def _run(path):
    with RunWriter(path, label_names=["a"]) as run:
        run.write({"frame": 0, "label": "a", "distribution": {"a": 1.0}})
    return path


@pytest.mark.parametrize("document", ["[" * 200_000 + "]" * 200_000,
                                      '{"format": "pliss-run", "version": 1' + "0" * 5000 + "}"],
                         ids=["nested", "long-integer"])
def test_json_nested_past_the_stack_or_with_a_huge_integer_is_a_named_error(tmp_path, document):
    path = _run(tmp_path / "run")
    (path / "run.json").write_text(document)
    with pytest.raises(PlissInputError, match=r"run\.json: not a RUN folder"):
        read_run(path)
    sequence = tmp_path / "seq"
    sequence.mkdir()
    (sequence / "sequence.json").write_text(document)
    with pytest.raises(PlissInputError, match=r"sequence\.json"):
        Sequence(sequence)
    (path / "run.json").write_text(json.dumps({"format": "pliss-run", "version": 1,
                                               "label_names": ["a"], "complete": False}))
    (path / "frames.jsonl").write_text(document + "\n" + document + "\n")
    with pytest.raises(PlissInputError, match="line 1: not valid JSON"):
        read_run(path)


def test_a_yaml_alias_bomb_is_refused_without_being_written_out(tmp_path):
    # Ten aliases a level, 10^7 items from a few hundred bytes (two levels more would make
    # their full repr exhaust the memory: the message must not hold it).
    from pliss.io.mapserver import read_map

    levels = ["a0: &a0 [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]"]
    levels += [f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 10) + "]" for k in range(1, 7)]
    (tmp_path / "map.yaml").write_text("\n".join(levels) + "\nimage: m.pgm\nresolution: 0.05\n"
                                       "origin: *a6\n")
    with pytest.raises(PlissInputError, match=r"field 'origin': expected \[x, y, yaw\]") as info:
        read_map(tmp_path / "map.yaml")
    assert len(str(info.value)) < 400
