"""Rendered Sequences generated once per test session at 160x120: small homes (a few hundred
frames) and, for the map paper's laser experiment, whole tours of three lab floors (about a
minute)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

FRAMES = 240
ROOMS = 4  # corridor, living room, kitchen, bathroom in every home
SIZE = (160, 120)


def generate(out: Path, seed: int, frames: int | None, *source: str) -> Path:
    """A rendered Sequence of a procedural home of ``ROOMS`` rooms (or of ``source``'s
    ``simworld generate`` options), ``frames`` long (``None``: a whole tour)."""
    # A separate process: OpenGL binds one platform per process, and other tests may have
    # imported it already.
    command = [sys.executable, "-c", "from simworld.cli import main; raise SystemExit(main())",
               "generate", *(source or ("--rooms", str(ROOMS))), "--seed", str(seed),
               *(("--frames", str(frames)) if frames else ()),
               "--frame-rate", "3", "--width", str(SIZE[0]), "--height", str(SIZE[1]),
               "--out", str(out)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        if "render" in done.stderr.lower() or "opengl" in done.stderr.lower():
            pytest.skip(f"rendering unavailable: {done.stderr.strip()[-300:]}")
        raise AssertionError(done.stderr)
    return out


@pytest.fixture(scope="session")
def homes(tmp_path_factory) -> dict[str, Path]:
    """Two training homes, a test home and a short home for resuming."""
    root = tmp_path_factory.mktemp("homes")
    return {
        "train-a": generate(root / "train-a", 21, FRAMES),
        "train-b": generate(root / "train-b", 22, FRAMES),
        "test": generate(root / "test", 23, FRAMES),
        "short": generate(root / "short", 24, 80),
    }


@pytest.fixture(scope="session")
def model(homes, tmp_path_factory) -> Path:
    """A CENTRIST 3x3 bundle trained on the two training homes."""
    from pliss.pipeline import train_model

    bundle = train_model([homes["train-a"], homes["train-b"]], kind="centrist3", every=3,
                         replicates=100, rng=0, progress=False)
    return bundle.save(tmp_path_factory.mktemp("model") / "model")


@pytest.fixture(scope="session")
def lab_floor(tmp_path_factory) -> dict[str, Path]:
    """The map paper's laser experiment in small: two generated lab floors to train on and
    the shipped Albert-B-like lab floor to label (whole tours)."""
    root = tmp_path_factory.mktemp("lab-floor")
    floor = ("--categories", "lab,lab,printer_room,lab,lab")
    return {
        "train-a": generate(root / "train-a", 31, None, *floor),
        "train-b": generate(root / "train-b", 32, None, *floor),
        "test": generate(root / "test", 33, None, "--scene", "albert_b_lab"),
    }
