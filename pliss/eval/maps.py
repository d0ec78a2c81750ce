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

import json
import os
import warnings
from pathlib import Path

import numpy as np
from matplotlib.path import Path as PolygonPath

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.io.npz import load_npz
from pliss.io.run import Run
from pliss.io.sequence import Sequence
from pliss.io.sequence_arrays import check_label_grid
from pliss.io.text import JSON_ERRORS, read_text
from pliss.maps.baseline import spread_to_nearest, trajectory_baseline


def read_map_labels(mapdir: str | os.PathLike) -> dict:
    """``labels``, ``accumulated_labels``, ``view_counts`` (H, W), ``names``, ``geometry``,
    and from ``report.json`` ``sequence_digest``, ``source`` (the RUN, or ``oracle``),
    ``run_digest`` (:attr:`pliss.io.run.Run.digest`) and ``dropped_labels`` (``--drop-label``;
    each None when it records none), and ``by_region`` (``--by-region``: the labels were read
    by the map's regions; False when it records none), checked.

    Raises
    ------
    PlissInputError
        A file missing or damaged, a label that is not -1 or an index into ``names``, a grid
        of no positive resolution, or view counts of another shape.
    """
    mapdir = Path(mapdir)
    if not mapdir.is_dir():
        raise PlissInputError("expected a map folder of `pliss map`, found no folder",
                              source=str(mapdir))
    content = "a map of `pliss map`"
    path = mapdir / "labels.npz"
    data = load_npz(path, ("labels", "accumulated_labels", "names", "resolution", "origin"),
                    content=content)
    labels, names, resolution, origin = check_label_grid(
        data["labels"], data["names"], data["resolution"], data["origin"], path)
    accumulated = check_label_grid(data["accumulated_labels"], names, resolution, origin,
                                   path, name="accumulated_labels")[0]
    counts = load_npz(mapdir / "probabilities.npz", ("view_counts",),
                      content=content)["view_counts"]
    if counts.shape != labels.shape or accumulated.shape != labels.shape:
        raise PlissInputError(f"expected one grid shape, got labels {labels.shape}, "
                              f"accumulated_labels {accumulated.shape} and probabilities.npz's "
                              f"view_counts {counts.shape}", source=str(mapdir))
    made = {}
    if not (mapdir / "report.json").is_file():  # a map put together by hand, or copied in part
        warnings.warn(f"{mapdir}: no report.json, so nothing ties the map to the Sequence and "
                      "RUN it is scored with (pliss map writes one)", stacklevel=2)
    else:
        try:
            made = json.loads(read_text(mapdir / "report.json"))
        except JSON_ERRORS:
            made = None
        if not isinstance(made, dict):
            raise PlissInputError("expected a JSON object (the report of `pliss map`)",
                                  source=str(mapdir / "report.json"))
    geometry = GridGeometry(shape=tuple(labels.shape), resolution=resolution, origin=origin)
    return {"labels": labels, "accumulated_labels": accumulated, "view_counts": counts,
            "names": names, "geometry": geometry,
            "by_region": made.get("by_region") is True,
            **{key: made.get(key) for key in ("sequence_digest", "source", "run_digest",
                                              "dropped_labels")}}


def _truth_indices(labels: np.ndarray, names, truth_names, rename: dict) -> np.ndarray:
    """Map label indices to truth indices (-2 for names the truth lacks, -1 unlabeled)."""
    lookup = []
    for name in names:
        name = rename.get(name, name)
        lookup.append(truth_names.index(name) if name in truth_names else -2)
    lookup = np.array([*lookup, -1])
    return lookup[np.where(labels >= 0, labels, len(names))]


def room_mask(room: dict, geometry: GridGeometry) -> np.ndarray:
    """Cells ``(H, W)`` whose centre lies in the room polygon and in none of its holes."""
    xs, ys = geometry.cell_centers()
    centres = np.column_stack([xs.ravel(), ys.ravel()])
    inside = PolygonPath(room["polygon"]).contains_points(centres)
    for hole in room.get("holes") or ():
        inside &= ~PolygonPath(hole).contains_points(centres)
    return inside.reshape(geometry.shape)


def _reader_onto(source: GridGeometry, target: GridGeometry):
    """``read(values, fill)``: a grid ``(H, W)`` of ``source`` read at the centre of every
    cell of ``target`` (``fill`` where a centre lies outside ``source``); the identity when
    the two grids are one."""
    if (source.shape == target.shape and np.isclose(source.resolution, target.resolution)
            and np.allclose(source.origin, target.origin)):
        return lambda values, fill: values
    xs, ys = target.cell_centers()
    centres = np.stack([xs, ys], axis=-1)
    inside = source.contains(centres)
    i, j = np.moveaxis(source.world_to_cell(centres), -1, 0)

    def read(values: np.ndarray, fill) -> np.ndarray:
        out = np.full(target.shape, fill, dtype=np.asarray(values).dtype)
        out[inside] = values[i[inside], j[inside]]
        return out

    return read


def read_run_map(sequence: Sequence, run: Run, mapdir: str | os.PathLike) -> dict:
    """:func:`read_map_labels` of a map of ``run`` over ``sequence``, refused when its
    ``report.json`` says it was made from another Sequence, from true labels
    (``--oracle-labels``), or from another RUN or this one before it changed."""
    result = read_map_labels(mapdir)
    if result["sequence_digest"] not in (None, sequence.digest):
        raise PlissInputError(
            f"the map was made from another Sequence (digest {result['sequence_digest']}; "
            f"{sequence.path}'s is {sequence.digest})", source=str(Path(mapdir) / "report.json"))
    if result["source"] == "oracle":
        raise PlissInputError(
            "the map was made from the Sequence's true labels (--oracle-labels), not from a "
            "RUN; its accuracy is in its report.json", source=str(Path(mapdir) / "report.json"))
    if result["run_digest"] not in (None, run.digest):
        raise PlissInputError(
            f"the map was made from another RUN ({result['source']}, digest "
            f"{result['run_digest']}) or from this one before it changed (now {run.digest}); "
            "make the map again with pliss map", source=str(Path(mapdir) / "report.json"))
    return result


def evaluate_map(sequence: Sequence, run: Run, mapdir: str | os.PathLike, *,
                 rename: dict | None = None) -> dict:
    """Map accuracy with and without the CRF, per class, the baseline and unentered rooms.

    Scored on the Sequence's label grid: a map of another grid (``pliss map --resolution``
    coarser than it) gives each label-grid cell the label of the map cell its centre lies in.

    Returns
    -------
    dict
        ``accuracy``, ``accuracy_no_crf``, ``trajectory_baseline`` (the robot's own cells
        labeled, :mod:`pliss.maps.baseline`), ``trajectory_nearest`` (the trajectory's labels
        spread to the nearest viewed cells): shares of the viewed room cells labeled right;
        ``per_class`` (category -> accuracy with the CRF), ``cells_viewed``, ``by_region``
        (the map's labels were read by its regions: ``accuracy`` is theirs) and, when the
        home has never-entered rooms, ``unentered`` (``cells_viewed`` and the four shares).
    """
    rename = dict(rename or {})
    result = read_run_map(sequence, run, mapdir)
    geometry = result["geometry"]
    truth = sequence.label_grid
    on_truth = _reader_onto(geometry, truth.geometry)
    if not on_truth(np.ones(geometry.shape, bool), False)[truth.labels >= 0].any():
        raise PlissInputError(
            f"the map's grid ({geometry.shape} cells of {geometry.resolution} m from "
            f"{geometry.origin}) covers no room of the Sequence's label grid "
            f"({truth.geometry.shape} of {truth.geometry.resolution} m from "
            f"{truth.geometry.origin})", source=str(Path(mapdir) / "labels.npz"))
    truth_names = list(truth.names)
    counted = (truth.labels >= 0) & (on_truth(result["view_counts"], 0) > 0)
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
    nearest = spread_to_nearest(baseline, result["view_counts"] > 0)
    predicted = {
        key: _truth_indices(on_truth(value, -1), names, truth_names, rename)
        for key, value in (("accuracy", result["labels"]),
                           ("accuracy_no_crf", result["accumulated_labels"]),
                           ("trajectory_baseline", baseline),
                           ("trajectory_nearest", nearest))
    }

    def scores(mask: np.ndarray) -> dict:
        if not mask.any():
            return {key: float("nan") for key in predicted}
        return {key: float((value[mask] == truth.labels[mask]).mean())
                for key, value in predicted.items()}

    report = {**scores(counted), "cells_viewed": int(counted.sum()),
              "by_region": result["by_region"]}
    report["per_class"] = {
        name: float((predicted["accuracy"][cells] == k).mean())
        for k, name in enumerate(truth_names)
        if (cells := counted & (truth.labels == k)).any()
    }
    if sequence.has("rooms.geojson"):
        unentered = np.zeros(truth.geometry.shape, bool)
        for room in sequence.rooms:
            if room.get("enterable", True) is False:
                unentered |= room_mask(room, truth.geometry)
        if unentered.any():
            mask = counted & unentered
            report["unentered"] = {**scores(mask), "cells_viewed": int(mask.sum())}
    return report
