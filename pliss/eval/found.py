"""What a run found, for a recording without ground truth (``pliss report`` of a real one).

Nothing is scored: :func:`summarise_run` counts the labels the run gave its frames, where it
detected changes (online and in its MAP segmentation), where it found new places and, given
its map, the cells each label covers; :func:`found_tables` sets them out as Markdown.
"""

from __future__ import annotations

import numpy as np

from pliss.eval.runs import online_changepoints
from pliss.io.run import Run


def summarise_run(run: Run, segmentation: np.ndarray | None = None,
                  map_labels: dict | None = None) -> dict:
    """The counts of ``pliss report``'s ``metrics.json`` for a Sequence without labels.

    Parameters
    ----------
    run : Run
    segmentation : (K,) int, optional
        The MAP segmentation's change points (``posterior.npz``'s ``changepoints``).
    map_labels : dict, optional
        :func:`pliss.eval.maps.read_run_map` of the RUN's map.

    Returns
    -------
    dict
        ``mode`` ("no ground truth"), ``frames``, ``complete``, ``labels`` (label -> frames
        labeled so, most first), ``changepoints`` (``online`` and ``segmentation`` frame
        lists, the latter None without a segmentation), ``new_places`` (label -> the frame
        it was found at), ``forgotten`` and, with a map, ``map`` (``cells_viewed`` and, with
        the CRF and without, label -> cells).
    """
    labels, counts = np.unique(np.asarray(run.labels).astype(str), return_counts=True)
    order = np.argsort(-counts, kind="stable")
    found = {str(run.labels[t]): int(run.frames[t]) for t in np.flatnonzero(run.new_place)}
    summary = {
        "mode": "no ground truth",
        "frames": len(run.frames),
        "complete": bool(run.complete),
        "labels": {str(labels[k]): int(counts[k]) for k in order},
        "changepoints": {
            "online": online_changepoints(run.map_run_length).tolist(),
            "segmentation": None if segmentation is None
            else np.asarray(segmentation, dtype=int).tolist(),
        },
        "new_places": found,
        "forgotten": dict(run.forgotten),
    }
    if map_labels is not None:
        viewed = map_labels["view_counts"] > 0
        summary["map"] = {"cells_viewed": int(viewed.sum()),
                          "labels": _cells(map_labels["labels"], map_labels["names"]),
                          "labels_no_crf": _cells(map_labels["accumulated_labels"],
                                                  map_labels["names"])}
    return summary


def _cells(grid: np.ndarray, names) -> dict[str, int]:
    counts = np.bincount(grid[grid >= 0].ravel(), minlength=len(names))
    order = np.argsort(-counts, kind="stable")
    return {str(names[k]): int(counts[k]) for k in order if counts[k]}


def found_tables(summary: dict) -> str:
    """Markdown of :func:`summarise_run`'s counts."""
    n = summary["frames"]
    changes = summary["changepoints"]
    lines = [
        f"No ground truth: nothing is scored. {n} frames"
        + ("." if summary["complete"] else " (the run is incomplete: it stopped there)."), "",
        "| label | frames | share (%) |", "|---|---|---|",
        *(f"| {name} | {count} | {100 * count / max(n, 1):.1f} |"
          for name, count in summary["labels"].items()),
        "",
        f"Change points detected online: {len(changes['online'])}"
        + ("" if changes["segmentation"] is None
           else f"; in the MAP segmentation after the run: {len(changes['segmentation'])}")
        + ".",
    ]
    if summary["new_places"]:
        lines.append("New places found: " + ", ".join(
            f"{name} at frame {frame}" for name, frame in summary["new_places"].items()) + ".")
    if summary["forgotten"]:
        lines.append("Forgotten (false alarms, or with `--forget-new-places`): "
                     + ", ".join(summary["forgotten"]) + ".")
    if "map" in summary:
        m = summary["map"]
        names = list(dict.fromkeys([*m["labels"], *m["labels_no_crf"]]))
        lines += ["", f"| map ({m['cells_viewed']} viewed cells) | cells with CRF | "
                  "cells, accumulation alone |", "|---|---|---|",
                  *(f"| {name} | {m['labels'].get(name, 0)} | {m['labels_no_crf'].get(name, 0)} |"
                    for name in names)]
    return "\n".join(lines)
