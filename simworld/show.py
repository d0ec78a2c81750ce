"""A PNG of a Sequence's plan: rooms by category, walls, glass, doors, furniture, the trajectory
and a few laser scans. It reads only the Sequence folder, so it shows any Sequence with
``rooms.geojson`` (the occupancy map stands in for walls when the ``home`` block is absent).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_path
from pliss.io.sequence import Sequence
from pliss.maps.outputs import label_colours


def show_sequence(path: str | os.PathLike, out: str | os.PathLike | None = None, *,
                  n_scans: int | None = None, dpi: int = 110) -> Path:
    """Draw the Sequence at ``path`` into ``out`` (default ``<path>/plan.png``) with ``n_scans``
    laser scans spread over the run (at most one a frame; default 4 when it has scans, and
    asked for, a Sequence without them is refused); return ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import PathPatch
    from matplotlib.patches import Polygon as PatchPolygon

    seq = Sequence(path)
    has_scans = seq.has("scans.npz") and seq.laser is not None and seq.has("poses.csv")
    if n_scans and not has_scans:  # asked for: drawing none would say nothing
        raise PlissInputError(f"--scans {n_scans}: the Sequence has no scans.npz, laser block "
                              "and poses.csv to draw scans from", source=str(seq.path))
    asked = n_scans is not None
    n_scans = (4 if has_scans else 0) if n_scans is None else n_scans
    out = Path(out) if out is not None else seq.path / "plan.png"
    # An import without poses has NaN rows: the line breaks there, and the start marker and
    # the scans are drawn at frames that have a pose; the title counts the rest.
    posed = (np.flatnonzero(np.isfinite(seq.poses).all(axis=1)) if seq.has("poses.csv")
             else np.zeros(0, int))
    unposed = seq.n_frames - len(posed) if seq.has("poses.csv") else 0
    if asked and n_scans > 0 and not len(posed):
        raise PlissInputError(f"--scans {n_scans}: no frame of poses.csv has a pose to draw a "
                              "scan from", source=str(seq.path))
    rooms = seq.rooms
    home = _home_block(seq)
    categories = sorted({r["category"] for r in rooms})
    colour = label_colours(categories, categories=categories)  # as pliss's figures
    fig, ax = plt.subplots(figsize=(10, 7))
    if seq.has("map.yaml"):
        grid = seq.occupancy_map
        ax.imshow(np.where(grid.occupied, 0.0, np.where(grid.free, 1.0, 0.8)), cmap="gray",
                  origin="lower", extent=grid.geometry.extent, vmin=0, vmax=1, zorder=0)
    for room in rooms:
        patch = PathPatch(_room_path(room), alpha=0.35 if room.get("enterable", True)
                          else 0.15, facecolor=colour[room["category"]], edgecolor="k",
                          linewidth=0.6, hatch=None if room.get("enterable", True) else "//",
                          zorder=1)
        ax.add_patch(patch)
        cx, cy = np.mean(room["polygon"], axis=0)
        ax.text(cx, cy, f"{room.get('name', room['id'])}\n{room['category']}", ha="center",
                va="center", fontsize=7, zorder=5)
    for footprint in home["furniture"]:
        ax.add_patch(PatchPolygon(footprint, closed=True, facecolor="0.55",
                                  edgecolor="0.3", linewidth=0.4, zorder=2))
    for start, end in home["glass_walls"]:
        xs, ys = zip(start, end, strict=True)
        ax.plot(xs, ys, color="deepskyblue", linewidth=3, zorder=3)
    for p, n, width in home["doors"]:
        along = np.array([n[1], -n[0]]) * width / 2
        ax.plot(*np.stack([p - along, p + along]).T, color="darkorange", linewidth=3, zorder=4)
    if seq.has("poses.csv"):
        poses = seq.poses
        ax.plot(poses[:, 0], poses[:, 1], color="crimson", linewidth=0.8, zorder=6,
                label="trajectory")
        if len(posed):
            ax.plot(*poses[posed[0], :2], "o", color="crimson", zorder=7)
        if seq.has("scans.npz") and seq.laser is not None and n_scans > 0:
            angles = seq.laser.angles + seq.laser.mount.yaw
            ranges = seq.scans
            # At most one scan a frame: more would draw the same scans again.
            picks = np.linspace(0, len(posed) - 1, min(n_scans, len(posed))).round().astype(int)
            for k in posed[picks]:
                x, y, yaw = poses[k]
                ok = np.isfinite(ranges[k])
                ex = x + ranges[k][ok] * np.cos(yaw + angles[ok])
                ey = y + ranges[k][ok] * np.sin(yaw + angles[ok])
                ax.scatter(ex, ey, s=1.5, color="navy", zorder=6)
                ax.plot(x, y, "^", color="navy", markersize=4, zorder=7)
    handles = [PatchPolygon(np.zeros((3, 2)), facecolor=colour[c], alpha=0.5, label=c)
               for c in categories]
    if any(room.get("enterable", True) is False for room in rooms):
        handles.append(PatchPolygon(np.zeros((3, 2)), facecolor="white", edgecolor="k",
                                    hatch="//", label="never entered"))
    marks = [("furniture", dict(marker="s", color="0.55", linestyle="none"),
              bool(home["furniture"])),
             ("glass wall", dict(color="deepskyblue", linewidth=3), bool(home["glass_walls"])),
             ("door", dict(color="darkorange", linewidth=3), bool(home["doors"])),
             ("trajectory", dict(color="crimson", linewidth=0.8), seq.has("poses.csv")),
             ("start", dict(marker="o", color="crimson", linestyle="none"), bool(len(posed))),
             ("laser scan, from the marked pose",
              dict(marker="^", color="navy", markersize=4, linestyle="none"),
              has_scans and n_scans > 0 and bool(len(posed)))]
    handles += [Line2D([], [], label=label, **style) for label, style, drawn in marks if drawn]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    without = f", {unposed} without a pose" if unposed else ""
    ax.set_title(f"{home.get('name', seq.path.name)}: {seq.n_frames} frames{without}")
    fig.tight_layout()
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=dpi, bbox_inches="tight")  # the legend whole
    plt.close(fig)
    return out


def _home_block(seq: Sequence) -> dict[str, list]:
    """What ``show`` draws of ``sequence.json``'s ``home`` block (written by simworld), each
    field checked: furniture footprints, glass walls ``(start, end)``, doors ``(position,
    normal, width)``; a wrong field is an error naming it."""
    home = seq.meta.get("home", {})
    if not isinstance(home, dict):
        raise PlissInputError(f"field 'home': expected an object, got {home!r}",
                              source=str(seq.meta_path))

    def items(key: str) -> list:
        value = home.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise PlissInputError(f"field 'home.{key}': expected a list of objects",
                                  source=str(seq.meta_path))
        return value

    def numbers(item: dict, key: str, k: int, block: str, shape: tuple, wanted: str):
        """``item[key]`` as finite floats of ``shape`` (``-1``: any length)."""
        try:
            value = np.asarray(item[key], dtype=float)
        except (KeyError, TypeError, ValueError):
            value = None
        if (value is None or value.ndim != len(shape) or not np.isfinite(value).all()
                or any(n not in (-1, m) for n, m in zip(shape, value.shape, strict=True))):
            raise PlissInputError(f"field 'home.{block}[{k}].{key}': expected {wanted}, got "
                                  f"{item.get(key, 'nothing')!r}", source=str(seq.meta_path))
        return value

    def width(door: dict, k: int) -> float:
        value = float(numbers(door, "width", k, "doors", (), "a width in metres"))
        if value <= 0:
            raise PlissInputError(f"field 'home.doors[{k}].width': expected metres > 0, got "
                                  f"{value:g}", source=str(seq.meta_path))
        return value

    pair = ((2,), "[x, y] in metres")
    walls = items("glass_walls")
    return {
        "furniture": [numbers(f, "footprint", k, "furniture", (-1, 2), "a list of [x, y]")
                      for k, f in enumerate(items("furniture"))],
        "glass_walls": [(numbers(w, "start", k, "glass_walls", *pair),
                         numbers(w, "end", k, "glass_walls", *pair)) for k, w in enumerate(walls)],
        "doors": [(numbers(d, "position", k, "doors", *pair),
                   numbers(d, "normal", k, "doors", *pair),
                   width(d, k))
                  for k, d in enumerate(items("doors"))],
    }


def _room_path(room: dict):
    """The room's outline with its holes as one matplotlib path (holes wound against the
    outline, so they are left unfilled)."""
    from matplotlib.path import Path as DrawnPath
    from shapely.geometry import Polygon
    from shapely.geometry.polygon import orient

    polygon = orient(Polygon(room["polygon"], room.get("holes") or ()), sign=1.0)
    rings = [np.asarray(polygon.exterior.coords)] + [np.asarray(r.coords)
                                                      for r in polygon.interiors]
    codes = [np.r_[DrawnPath.MOVETO, np.full(len(r) - 2, DrawnPath.LINETO),
                   DrawnPath.CLOSEPOLY] for r in rings]
    return DrawnPath(np.concatenate(rings), np.concatenate(codes))
