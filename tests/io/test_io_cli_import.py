"""``pliss import`` end to end: exit codes, summary, the VPC-like tree, the benchmark."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import cv2
import numpy as np
from io_recording_makers import sample_image, write_bag

from pliss.cli import main
from pliss.io.mapserver import OccupancyMap, write_map
from pliss.io.sequence import Sequence

REPO = Path(__file__).resolve().parents[2]


def test_import_a_bag_with_a_map(tmp_path, capsys):
    bag = tmp_path / "run.bag"
    write_bag(bag, ros1=True)
    occupancy = np.zeros((3, 4))
    occupancy[0, 0] = 1.0
    write_map(tmp_path / "map.yaml", OccupancyMap(occupancy=occupancy, resolution=0.1))
    status = main(["import", str(bag), "--format", "rosbag", "--out", str(tmp_path / "seq"),
                   "--map", str(tmp_path / "map.yaml"), "--stride", "2"])
    assert status == 0
    out = capsys.readouterr().out
    assert "frames 3, with scan 3, with pose 3" in out and "time span" in out
    seq = Sequence(tmp_path / "seq")
    assert seq.n_frames == 3 and seq.occupancy_map.occupied.sum() == 1
    assert np.array_equal(seq.read_frame(1), sample_image(2))


def test_missing_topic_exits_2_listing_topics(tmp_path, capsys):
    bag = tmp_path / "run.bag"
    write_bag(bag, ros1=True)
    status = main(["import", str(bag), "--format", "rosbag", "--out", str(tmp_path / "seq"),
                   "--scan-topic", "/base_scan"])
    assert status == 2
    err = capsys.readouterr().err
    assert "/base_scan" in err and "/scan (sensor_msgs/msg/LaserScan)" in err
    assert not (tmp_path / "seq").exists()


def test_clock_file_names_need_their_unit(tmp_path, capsys):
    folder = tmp_path / "frames"
    folder.mkdir()
    for k, name in enumerate(["23-59-58", "23-59-59"]):
        cv2.imwrite(str(folder / f"{name}.png"), sample_image(k))
    out = tmp_path / "seq"
    assert main(["import", str(folder), "--format", "images", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "23-59-58.png" in err and "--time-unit clock" in err and not out.exists()
    assert main(["import", str(folder), "--format", "images", "--out", str(out),
                 "--time-unit", "clock"]) == 0
    assert Sequence(out).times.tolist() == [86398.0, 86399.0]


def test_vpc_like_tree_gives_one_sequence_per_floor(tmp_path, capsys):
    root = tmp_path / "vpc"
    for home in ("home1/floor1", "home2/floor1"):
        folder = root / home
        folder.mkdir(parents=True)
        for k in range(3):
            cv2.imwrite(str(folder / f"img_{k}.png"), sample_image(k))
        (folder / "labels.csv").write_text("frame,category\n0,kitchen\n1,kitchen\n2,hall\n")
    status = main(["import", str(root), "--format", "images", "--frame-rate", "5",
                   "--labels", "labels.csv", "--out", str(tmp_path / "out")])
    assert status == 0
    for home in ("home1/floor1", "home2/floor1"):
        seq = Sequence(tmp_path / "out" / home)
        assert seq.n_frames == 3 and seq.categories.tolist() == ["kitchen", "kitchen", "hall"]
        np.testing.assert_allclose(seq.times, [0.0, 0.2, 0.4])
    assert capsys.readouterr().out.count("imported") == 2
    # Inside the recording, the Sequence's frames would be the next import's images.
    inside = root / "home1" / "floor1" / "seq"
    assert main(["import", str(root / "home1" / "floor1"), "--format", "images",
                 "--frame-rate", "5", "--out", str(inside)]) == 2
    assert "--out: " in capsys.readouterr().err and not inside.exists()


def test_a_tree_that_fails_part_way_says_nothing_was_imported(tmp_path, capsys):
    root = tmp_path / "vpc"
    for home in ("home1", "home2"):
        (root / home).mkdir(parents=True)
        for k in range(3):
            image = sample_image(k) if home == "home1" or k < 2 else sample_image(k)[:20, :20]
            cv2.imwrite(str(root / home / f"img_{k}.png"), image)
    (root / "home1" / "labels.csv").write_text("frame,category\n0,k\x1bitchen\n1,k\n2,k\n")
    args = ["import", str(root), "--format", "images", "--frame-rate", "5",
            "--out", str(tmp_path / "out")]
    assert main(args) == 2  # home2 changes size at its last frame
    captured = capsys.readouterr()
    assert "home2: image 'img_2.png' is 20x20" in captured.err  # after home1 was imported
    assert "imported" not in captured.out and not (tmp_path / "out").exists()
    assert main([*args, "--labels", "labels.csv"]) == 2
    assert ("home1/labels.csv: line 2, column 'category': the name 'k\\x1bitchen' holds the "
            "control character" in capsys.readouterr().err)


def test_io_benchmark_quick_runs():
    result = subprocess.run([sys.executable, str(REPO / "benchmarks" / "io.py"), "--quick"],
                            capture_output=True, text=True, timeout=300, cwd=REPO)
    assert result.returncode == 0, result.stderr
    assert "import frames/s, png=fast" in result.stdout and "traced_peak" in result.stdout


def test_an_imported_bag_feeds_pliss_map(tmp_path):
    from pliss.cli import COMMANDS

    if "map" not in COMMANDS:
        return
    bag = tmp_path / "run.bag"
    write_bag(bag, ros1=True, n_images=10, odom_times=1000 - 0.05 + 0.05 * np.arange(18))
    occupancy = np.zeros((60, 60))
    occupancy[[0, -1], :] = 1.0  # outer walls
    occupancy[:, [0, -1]] = 1.0
    occupancy[:, 30] = 1.0  # a wall between two rooms, with a door
    occupancy[25:35, 30] = 0.0
    write_map(tmp_path / "map.yaml",
              OccupancyMap(occupancy=occupancy, resolution=0.1, origin=(-3.0, -3.0, 0.0)))
    (tmp_path / "labels.csv").write_text("frame,category\n" + "".join(
        f"{k},{'kitchen' if k < 5 else 'hall'}\n" for k in range(10)))
    assert main(["import", str(bag), "--format", "rosbag", "--map", str(tmp_path / "map.yaml"),
                 "--labels", str(tmp_path / "labels.csv"), "--drop-unsynced",
                 "--out", str(tmp_path / "seq")]) == 0
    seq = Sequence(tmp_path / "seq")
    assert seq.n_frames == 9 and np.isfinite(seq.poses).all()  # the last image had no odometry
    assert main(["map", str(tmp_path / "seq"), "--oracle-labels",
                 "--out", str(tmp_path / "mapdir")]) == 0
    assert (tmp_path / "mapdir" / "report.json").exists()


def test_recordings_of_one_name_and_length_get_their_own_digest(tmp_path, monkeypatch):
    # The Sequence digest covers sequence.json: two recordings named "frames" of as many
    # frames at one rate shared it, so a RUN of one was taken for a RUN of the other.
    digests = {}
    for which, offset, png in (("a", 0, "fast"), ("a", 0, "small"), ("b", 3, "fast")):
        folder = tmp_path / which / "frames"
        folder.mkdir(parents=True, exist_ok=True)
        for k in range(3):
            cv2.imwrite(str(folder / f"img_{k}.png"), sample_image(k + offset))
        monkeypatch.chdir(tmp_path / which)
        out = tmp_path / f"seq-{which}-{png}"
        assert main(["import", "frames", "--format", "images", "--frame-rate", "5",
                     "--png", png, "--out", str(out)]) == 0
        digests[which, png] = Sequence(out).digest
    assert digests["a", "fast"] != digests["b", "fast"]
    assert digests["a", "fast"] == digests["a", "small"]  # the pixels, not the PNG bytes
