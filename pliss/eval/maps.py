"""Scoring a labeled map (a MAPDIR of ``pliss map``) against the Sequence's label grid.

Counted over the **viewed** cells that lie in a room (the map-labeling paper's measure): the
labels after the CRF, before it (accumulation alone), and the trajectory-only baseline (each
frame's distribution in the robot's own cell; viewed cells it leaves unlabeled count as
wrong, which is the point of the comparison). Rooms the robot never entered
(``enterable: false`` in ``rooms.geojson``) are scored on their own.

Map labels that are not categories (discovered ``new-*`` labels) are translated first with
``rename`` (e.g. to the category of the room a label was matched to); labels still unknown
to the label grid count as wrong.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from matplotlib.path import Path as PolygonPath

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.io.npz import load_npz
from pliss.io.run import Run
from pliss.io.sequence import Sequence
from pliss.maps.baseline import trajectory_baseline


def read_map_labels(mapdir: str | os.PathLike) -> dict:
    """``labels``, ``accumulated_labels``, ``view_counts`` (H, W), ``names``, ``geometry``."""
    mapdir = Path(mapdir)
    if not mapdir.is_dir():
        raise PlissInputError("expected a map folder of `pliss map`, found no folder",
                              source=str(mapdir))
    content = "a map of `pliss map`"
    data = load_npz(mapdir / "labels.npz",
                    ("labels", "accumulated_labels", "names", "resolution", "origin"),
                    content=content)
    counts = load_npz(mapdir / "probabilities.npz", ("view_counts",),
                      content=content)["view_counts"]
    labels, accumulated = data["labels"], data["accumulated_labels"]
    try:
        names = tuple(str(n) for n in data["names"])
        resolution = float(data["resolution"])
        origin = tuple(float(v) for v in data["origin"][:2])
    except (TypeError, ValueError, IndexError) as exc:
        raise PlissInputError(f"cannot read {content}'s geometry ({exc})",
                              source=str(mapdir / "labels.npz")) from None
    geometry = GridGeometry(shape=tuple(labels.shape), resolution=resolution, origin=origin)
    return {"labels": labels, "accumulated_labels": accumulated, "view_counts": counts,
            "names": names, "geometry": geometry}


def _truth_indices(labels: np.ndarray, names, truth_names, rename: dict) -> np.ndarray:
    """Map label indices to truth indices (-2 for names the truth lacks, -1 unlabeled)."""
    lookup = []
    for name in names:
        name = rename.get(name, name)
        lookup.append(truth_names.index(name) if name in truth_names else -2)
    lookup = np.array([*lookup, -1])
    return lookup[np.where(labels >= 0, labels, len(names))]


def room_mask(room: dict, geometry: GridGeometry) -> np.ndarray:
    """Cells ``(H, W)`` whose centre lies in the room polygon."""
    xs, ys = geometry.cell_centers()
    inside = PolygonPath(room["polygon"]).contains_points(np.column_stack([xs.ravel(),
                                                                           ys.ravel()]))
    return inside.reshape(geometry.shape)


def evaluate_map(sequence: Sequence, run: Run, mapdir: str | os.PathLike, *,
                 rename: dict | None = None) -> dict:
    """Map accuracy with and without the CRF, per class, the baseline and unentered rooms.

    Returns
    -------
    dict
        ``accuracy``, ``accuracy_no_crf``, ``trajectory_baseline`` (shares of the viewed room
        cells labeled right), ``per_class`` (category -> accuracy with the CRF),
        ``cells_viewed`` and, when the home has never-entered rooms, ``unentered``
        (``cells_viewed``, ``accuracy``, ``accuracy_no_crf``, ``trajectory_baseline``).
    """
    rename = dict(rename or {})
    result = read_map_labels(mapdir)
    geometry = result["geometry"]
    truth = sequence.label_grid
    if truth.labels.shape != geometry.shape:
        raise PlissInputError(
            f"labels.npz: the map's grid {geometry.shape} is not the label grid's "
            f"{truth.labels.shape}; score maps made at the map's own resolution",
            source=str(Path(mapdir) / "labels.npz"))
    truth_names = list(truth.names)
    counted = (truth.labels >= 0) & (result["view_counts"] > 0)
    names = result["names"]
    run_index = {n: k for k, n in enumerate(run.label_names)}
    missing = [n for n in names if n not in run_index]
    if missing:
        raise PlissInputError(f"labels {missing} of the map are not labels of the run",
                              source=str(Path(mapdir) / "labels.npz"))
    distributions = run.probabilities[:, [run_index[n] for n in names]]
    totals = distributions.sum(axis=1)
    rows = totals > 1e-12
    baseline = trajectory_baseline(sequence.poses[run.frames[rows]],
                                   distributions[rows] / totals[rows, None], geometry).labels()
    predicted = {
        "accuracy": _truth_indices(result["labels"], names, truth_names, rename),
        "accuracy_no_crf": _truth_indices(result["accumulated_labels"], names, truth_names,
                                          rename),
        "trajectory_baseline": _truth_indices(baseline, names, truth_names, rename),
    }

    def scores(mask: np.ndarray) -> dict:
        if not mask.any():
            return {key: float("nan") for key in predicted}
        return {key: float((value[mask] == truth.labels[mask]).mean())
                for key, value in predicted.items()}

    report = {**scores(counted), "cells_viewed": int(counted.sum())}
    report["per_class"] = {
        name: float((predicted["accuracy"][cells] == k).mean())
        for k, name in enumerate(truth_names)
        if (cells := counted & (truth.labels == k)).any()
    }
    if sequence.has("rooms.geojson"):
        unentered = np.zeros(geometry.shape, bool)
        for room in sequence.rooms:
            if room.get("enterable", True) is False:
                unentered |= room_mask(room, geometry)
        if unentered.any():
            mask = counted & unentered
            report["unentered"] = {**scores(mask), "cells_viewed": int(mask.sum())}
    return report
