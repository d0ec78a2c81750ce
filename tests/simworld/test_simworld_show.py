"""The plan drawing: rooms drawn as rooms.geojson gives them."""

from __future__ import annotations

import matplotlib
import numpy as np

from simworld.show import _room_path

matplotlib.use("Agg")


def _filled(room: dict) -> np.ndarray:
    """The room drawn black on white over [0, 4] m square, 100 x 100 pixels; True where
    filled (row 0 at the top)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import PathPatch

    fig, ax = plt.subplots(figsize=(2, 2), dpi=50)
    ax.add_patch(PathPatch(_room_path(room), facecolor="k", edgecolor="none"))
    ax.set_xlim(0, 4)
    ax.set_ylim(0, 4)
    ax.axis("off")
    fig.subplots_adjust(0, 0, 1, 1)
    fig.canvas.draw()
    red = np.asarray(fig.canvas.buffer_rgba())[..., 0]
    plt.close(fig)
    return red < 128


def test_a_room_is_drawn_without_its_holes():
    # Wound either way in the file, the hole is left unfilled.
    hole = [[1, 1], [3, 1], [3, 3], [1, 3]]
    for outline in ([[0, 0], [4, 0], [4, 4], [0, 4]], [[0, 0], [0, 4], [4, 4], [4, 0]]):
        for holes in ([hole], [hole[::-1]]):
            filled = _filled({"polygon": outline, "holes": holes})
            assert filled[5:20, 5:95].all() and filled[80:95, 5:95].all()
            assert not filled[30:70, 30:70].any()
    assert _filled({"polygon": [[0, 0], [4, 0], [4, 4], [0, 4]]})[5:95, 5:95].all()
