"""Write a labeled map: arrays, a colour image with legend, region polygons, a report.

Everything goes into one folder written atomically (it appears complete or not at all):

* ``labels.npz``: ``labels`` (H, W) int32 indexing ``names``, -1 unviewed (after the CRF
  when it ran), ``accumulated_labels`` (before it), ``names``, ``resolution``, ``origin``
  ``(x, y, yaw)`` as in the input map's YAML, map order (row 0 = lowest y); read by region,
  ``map_regions`` (H, W) int32, each cell's region (:mod:`pliss.maps.regions`);
* ``probabilities.npz``: ``viewed_probabilities`` (h, w, L) over the viewed cells' bounding box,
  rows ``window[0]:window[1]`` and columns ``window[2]:window[3]`` of the grid (uniform
  outside it), ``window`` (4,) int, ``view_counts`` (H, W), ``names``, ``resolution``,
  ``origin``;
* ``labels.png``: the part of the map frames viewed (with a margin), the labels in colour
  (:func:`label_colours`) with a legend of those shown, occupied cells black when given, north
  up;
* ``regions.geojson``: one MultiPolygon feature per label (map metres), cell-exact;
* ``report.json``: CRF energy before and after, frame counts, settings, accuracy if known.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from pliss.io.atomic import atomic_directory
from pliss.io.images import natural_key
from pliss.maps.crf import bounding_window
from pliss.maps.label_map import MapLabeling


def region_polygons(labels: np.ndarray, geometry, n_labels: int) -> list:
    """One shapely (Multi)Polygon per label covering its cells exactly (None if no cell)."""
    import shapely

    res = geometry.resolution
    x0, y0 = geometry.origin
    regions = []
    for label in range(n_labels):
        mask = np.pad(labels == label, ((0, 0), (1, 1)))
        step = np.diff(mask.astype(np.int8), axis=1)  # runs of cells along each row
        starts, ends = np.nonzero(step == 1), np.nonzero(step == -1)
        if starts[0].size == 0:
            regions.append(None)
            continue
        rows = starts[0]
        boxes = shapely.box(x0 + starts[1] * res, y0 + rows * res, x0 + ends[1] * res,
                            y0 + (rows + 1) * res)
        regions.append(shapely.coverage_union_all(boxes))
    return regions


def _geojson(result: MapLabeling) -> dict:
    import shapely

    features = []
    regions = region_polygons(result.labels, result.geometry, len(result.names))
    for label, region in enumerate(regions):
        if region is None:
            continue
        if region.geom_type == "Polygon":
            region = shapely.MultiPolygon([region])
        geometry = json.loads(shapely.to_geojson(region))
        features.append({
            "type": "Feature",
            "properties": {"label": label, "category": result.names[label],
                           "area_m2": round(float(region.area), 6)},
            "geometry": geometry,
        })
    return {"type": "FeatureCollection", "features": features}


UNVIEWED = (0.92, 0.92, 0.92)
"""Colour of the cells no frame viewed (and of the area outside the map)."""
OCCUPIED = (0.0, 0.0, 0.0)
"""Colour of the occupied cells (walls, furniture) where the figure has an occupancy map."""
UNMATCHED = "unmatched label"
"""A discovered label that was matched to no category (one colour for every such label)."""


def label_colours(names, *, categories=()) -> dict[str, tuple]:
    """A colour per label name, the same in every figure drawn with the same ``categories``.

    The categories (sorted; e.g. a Sequence's) take tab20's colours in order (its greys
    aside), then tab20b's and tab20c's (past 54 names they repeat), then the other names
    (sorted, discovered ``new-N`` labels last, ``new-2`` before ``new-10``); ``transition``
    is grey, ``unmatched label`` lilac. So a kitchen keeps its colour across a report's
    strips and maps whatever labels each of them shows.

    Parameters
    ----------
    names : iterable of str
        The labels to colour.
    categories : iterable of str
        The categories that fix the order (names among them need not be given).

    Returns
    -------
    dict
        ``{name: (r, g, b)}`` for every name and category, floats in [0, 1].
    """
    import matplotlib.pyplot as plt

    tab20 = plt.get_cmap("tab20").colors
    # Strong colours first, then their light pairs; tab20's greys (14, 15) left to
    # transition; then tab20b's and tab20c's but for its greys: 54 before one repeats.
    palette = [tab20[k] for k in [*range(0, 20, 2), *range(1, 20, 2)] if k not in (14, 15)]
    palette += [*plt.get_cmap("tab20b").colors, *plt.get_cmap("tab20c").colors[:16]]
    known = sorted(set(map(str, categories)) - {"transition", UNMATCHED})
    rest = set(map(str, names)) - set(known) - {"transition", UNMATCHED}
    rest_order = sorted(rest, key=lambda n: (n.startswith("new-"), natural_key(n)))
    colours = {}
    for k, name in enumerate([*known, *rest_order]):
        colours[name] = palette[k % len(palette)]
    colours["transition"] = (0.45, 0.45, 0.45)
    colours[UNMATCHED] = (0.75, 0.6, 0.85)
    return colours


def report_categories(sequence) -> list[str]:
    """The categories fixing a Sequence's figures' colours: its label grid's, else its
    ``label_names``, else those of its frames."""
    if sequence.has("label_grid.npz"):
        return list(sequence.label_grid.names)
    if sequence.label_names:
        return list(sequence.label_names)
    return sorted(set(sequence.categories.tolist())) if sequence.has("labels.csv") else []


def occupied_cells(sequence, geometry) -> np.ndarray | None:
    """The Sequence's occupied cells ``(H, W)`` bool when its ``map.yaml`` is on a grid of
    ``geometry``'s shape (the map's own cells), else None: what figures draw black."""
    if not sequence.has("map.yaml"):
        return None
    occupancy = sequence.occupancy_map
    return occupancy.occupied if occupancy.geometry.shape == tuple(geometry.shape) else None


def _png(result: MapLabeling, path: Path, occupied: np.ndarray | None = None,
         categories=()) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    colours = label_colours(result.names, categories=categories)
    table = np.array([*(colours[n] for n in result.names), UNVIEWED])
    # The part a frame viewed, with a margin: a robot's map is often mostly unknown around it.
    rows, cols = _drawn_window(result.view_counts > 0)
    labels = result.labels[rows, cols]
    rgb = table[np.where(labels >= 0, labels, len(result.names))]
    if occupied is not None:
        rgb[occupied[rows, cols]] = OCCUPIED
    h, w = rgb.shape[:2]
    side = min(max(8.0, max(h, w) / 150.0), 24.0) / max(h, w)  # inches a cell; 150 cells an inch
    fig, ax = plt.subplots(figsize=(max(4.0, side * w) + 2.5, max(3.0, side * h)))
    x0, y0 = result.geometry.origin
    res = result.geometry.resolution
    extent = (x0 + cols.start * res, x0 + cols.stop * res, y0 + rows.start * res,
              y0 + rows.stop * res)
    ax.imshow(rgb, origin="lower", extent=extent, interpolation="nearest")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    shown = np.unique(result.labels[result.labels >= 0])
    handles = [Patch(color=colours[result.names[k]], label=result.names[k]) for k in shown]
    handles.append(Patch(color=UNVIEWED, label="unviewed"))
    if occupied is not None:
        handles.append(Patch(color=OCCUPIED, label="occupied"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)


def _drawn_window(viewed: np.ndarray, margin: float = 0.05) -> tuple[slice, slice]:
    """Rows and columns of the viewed cells' bounding box, widened on each side by ``margin``
    of its larger side (the whole map when no cell was viewed)."""
    h, w = viewed.shape
    if not viewed.any():
        return slice(0, h), slice(0, w)
    (r0, r1), (c0, c1) = ((s.start, s.stop) for s in bounding_window(viewed))
    pad = max(1, int(margin * max(r1 - r0, c1 - c0)))
    return slice(max(r0 - pad, 0), min(r1 + pad, h)), slice(max(c0 - pad, 0), min(c1 + pad, w))


def write_outputs(
    result: MapLabeling, out: str | os.PathLike, *, report: dict | None = None,
    occupied: np.ndarray | None = None, categories=(),
) -> Path:
    """Write ``result`` into the folder ``out`` (replacing it only once complete).

    Parameters
    ----------
    result : MapLabeling
        What :func:`pliss.maps.label_map.label_map` returned.
    out : path-like
        The MAPDIR.
    report : dict, optional
        Extra JSON-serialisable entries for ``report.json`` (settings, accuracy).
    occupied : (H, W) bool, optional
        Occupied cells on the map's grid, drawn black in ``labels.png``.
    categories : iterable of str
        The Sequence's categories, which fix ``labels.png``'s colours as in the report's
        figures (:func:`label_colours`).

    Returns
    -------
    Path
        ``out``.
    """
    out = Path(out)
    geometry = result.geometry
    origin = np.array([*geometry.origin, 0.0])
    names = np.array(result.names, dtype=str)
    with atomic_directory(out, marker="report.json") as tmp:
        np.savez_compressed(
            tmp / "labels.npz", labels=result.labels.astype(np.int32),
            accumulated_labels=result.accumulated_labels.astype(np.int32), names=names,
            resolution=geometry.resolution, origin=origin,
            **({} if result.regions is None
               else {"map_regions": result.regions.astype(np.int32)}),
        )
        window = result.accumulation.window  # every cell outside it is uniform
        rows, cols = window
        np.savez_compressed(
            tmp / "probabilities.npz",
            viewed_probabilities=result.accumulation.probabilities(window),
            window=np.array([rows.start, rows.stop, cols.start, cols.stop], dtype=np.int64),
            view_counts=result.view_counts.astype(np.int32), names=names,
            resolution=geometry.resolution, origin=origin,
        )
        _png(result, tmp / "labels.png", occupied, categories)
        (tmp / "regions.geojson").write_text(json.dumps(_geojson(result)), encoding="utf-8")
        summary = {
            "sensor": result.sensor, "names": list(result.names),
            "n_frames": result.n_frames, "n_frames_without_view": result.n_frames_without_view,
            "n_frames_without_pose": result.n_frames_without_pose,
            "n_cells_viewed": int((result.view_counts > 0).sum()),
            "crf": result.energy_after is not None, "backend": result.backend,
            "energy_before": result.energy_before, "energy_after": result.energy_after,
            "crf_cycles": result.crf_cycles,
            **(report or {}),
        }
        (tmp / "report.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return out
