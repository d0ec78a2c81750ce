"""Small rendered homes, generated once per test session (160x120, a few hundred frames)."""

from __future__ import annotations

from pathlib import Path

import pytest

FRAMES = 240
ROOMS = 4  # corridor, living room, kitchen, bathroom in every home
SIZE = (160, 120)


def _generate(out: Path, seed: int, frames: int) -> Path:
    pytest.importorskip("pyrender")
    from simworld.generate import generate_home
    from simworld.render.sequence import sequence_renderer
    from simworld.sequence_writer import write_sequence
    from simworld.trajectory import TrajectoryConfig, make_trajectory

    home = generate_home(ROOMS, rng=seed)
    # 3 Hz: a whole tour of the home fits in a few hundred frames.
    trajectory = make_trajectory(home, frames, config=TrajectoryConfig(frame_rate=3.0), rng=seed)
    try:
        render = sequence_renderer(home, rng=seed, width=SIZE[0], height=SIZE[1])
    except Exception as exc:  # no OpenGL backend on this machine
        pytest.skip(f"rendering unavailable: {exc}")
    write_sequence(home, trajectory, out, render=render, rng=seed)
    return out


@pytest.fixture(scope="session")
def homes(tmp_path_factory) -> dict[str, Path]:
    """Two training homes, a test home and a short home for resuming."""
    root = tmp_path_factory.mktemp("homes")
    return {
        "train-a": _generate(root / "train-a", 21, FRAMES),
        "train-b": _generate(root / "train-b", 22, FRAMES),
        "test": _generate(root / "test", 23, FRAMES),
        "short": _generate(root / "short", 24, 80),
    }


@pytest.fixture(scope="session")
def model(homes, tmp_path_factory) -> Path:
    """A CENTRIST 3x3 bundle trained on the two training homes."""
    from pliss.pipeline import train_model

    bundle = train_model([homes["train-a"], homes["train-b"]], kind="centrist3", every=3,
                         replicates=100, rng=0, progress=False)
    return bundle.save(tmp_path_factory.mktemp("model") / "model")
