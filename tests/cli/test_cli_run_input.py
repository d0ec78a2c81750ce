"""pliss run reads a Sequence: what else it is given is named as not one."""

from __future__ import annotations

import cv2
import numpy as np

from pliss.cli import main


def test_a_run_is_of_a_sequence_only(tmp_path, capsys):
    missing = tmp_path / "nothing"
    assert main(["run", str(missing), "--unsupervised", "--out", str(tmp_path / "r")]) == 2
    assert (capsys.readouterr().err == f"pliss run: error: {missing}: expected a Sequence "
            "folder (with sequence.json); nothing is there\n")
    images = tmp_path / "images"
    images.mkdir()
    cv2.imwrite(str(images / "a.png"), np.zeros((8, 8), np.uint8))
    for given in (images, images / "a.png"):
        assert main(["run", str(given), "--unsupervised", "--out", str(tmp_path / "r")]) == 2
        assert "expected a Sequence folder (with sequence.json)" in capsys.readouterr().err
    assert not (tmp_path / "r").exists()
