"""What a run found, for a recording without ground truth (``pliss report`` of a real one).

Nothing is scored: :func:`summarise_run` counts the labels the run gave its frames, where it
detected changes (online and in its MAP segmentation), where it found new places and, given
its map, the cells each label covers; :func:`found_tables` sets them out as Markdown.
"""

from __future__ import annotations

import numpy as np

from pliss.eval.runs import online_changepoints
from pliss.io.run import Run
from pliss.io.text import markdown_text as md


def summarise_run(run: Run, segmentation: np.ndarray | None = None,
                  map_labels: dict | None = None, *, sequence_frames: int | None = None,
                  keep_new_places: bool | None = None) -> dict:
    """The counts of ``pliss report``'s ``metrics.json`` for a Sequence without labels.

    Parameters
    ----------
    run : Run
    segmentation : (K,) int, optional
        The MAP segmentation's change points (``posterior.npz``'s ``changepoints``).
    map_labels : dict, optional
        :func:`pliss.eval.maps.read_run_map` of the RUN's map.
    sequence_frames : int, optional
        The Sequence's frame count (an interrupted run holds fewer).
    keep_new_places : bool, optional
        The RUN's setting (False under ``--forget-new-places``), which says why places were
        forgotten.

    Returns
    -------
    dict
        ``mode`` ("no ground truth"), ``frames`` (and ``sequence_frames`` when given),
        ``complete``, ``labels`` (label -> frames labeled so, most first), ``changepoints``
        (``segmentation`` and ``online`` frame lists; the first None without a
        segmentation, the second None when the RUN records no run lengths), ``new_places``
        (label -> the frame it was found at, forgotten ones too), ``forgotten`` (label ->
        the frame it was forgotten at), ``keep_new_places`` (as given) and, with a map,
        ``map`` (:func:`map_cells`).
    """
    labels, counts = np.unique(np.asarray(run.labels).astype(str), return_counts=True)
    order = np.argsort(-counts, kind="stable")
    found = {str(run.labels[t]): int(run.frames[t]) for t in np.flatnonzero(run.new_place)}
    recorded = not np.any(np.asarray(run.map_run_length) < 0)  # -1: no run length written
    summary = {
        "mode": "no ground truth",
        "frames": len(run.frames),
        **({} if sequence_frames is None else {"sequence_frames": int(sequence_frames)}),
        "complete": bool(run.complete),
        "labels": {str(labels[k]): int(counts[k]) for k in order},
        "changepoints": {
            "segmentation": None if segmentation is None
            else np.asarray(segmentation, dtype=int).tolist(),
            "online": online_changepoints(run.map_run_length).tolist() if recorded else None,
        },
        "new_places": found,
        "forgotten": dict(run.forgotten),
        "keep_new_places": keep_new_places,
    }
    if map_labels is not None:
        summary["map"] = map_cells(map_labels)
    return summary


def map_cells(map_labels: dict) -> dict:
    """A map's ``cells_viewed``, its cells per label with the CRF (``labels``) and without
    (``labels_no_crf``), most first, and its ``dropped_labels``; ``map_labels`` is
    :func:`pliss.eval.maps.read_run_map`'s dict."""
    return {"cells_viewed": int((map_labels["view_counts"] > 0).sum()),
            "labels": _cells(map_labels["labels"], map_labels["names"]),
            "labels_no_crf": _cells(map_labels["accumulated_labels"], map_labels["names"]),
            "dropped_labels": list(map_labels.get("dropped_labels") or [])}


def _cells(grid: np.ndarray, names) -> dict[str, int]:
    counts = np.bincount(grid[grid >= 0].ravel(), minlength=len(names))
    order = np.argsort(-counts, kind="stable")
    return {str(names[k]): int(counts[k]) for k in order if counts[k]}


def found_tables(summary: dict) -> str:
    """Markdown of :func:`summarise_run`'s counts.

    Parameters
    ----------
    summary : dict
        :func:`summarise_run`'s result.

    Returns
    -------
    str
        A line of the frames, a table of the labels, the change points and places found,
        and a table of the map's cells when there is one.
    """
    n = summary["frames"]
    changes = summary["changepoints"]
    of = f" of the Sequence's {summary['sequence_frames']}" if "sequence_frames" in summary \
        else ""
    counted = []
    if changes["segmentation"] is not None:
        counted.append(f"{len(changes['segmentation'])} in the MAP segmentation after the run")
    if changes["online"] is not None:
        counted.append(f"{len(changes['online'])} detected online (a detection revised a few "
                       "frames later counts again)")
    lines = [
        f"No ground truth: nothing is scored. {n}{of} frames"
        + ("." if summary["complete"] else " (the run is incomplete: it stopped there)."), "",
        "| label | frames | share (%) |", "|---|---|---|",
        *(f"| {md(name)} | {count} | {100 * count / max(n, 1):.1f} |"
          for name, count in summary["labels"].items()),
        "", "Change points: " + ("; ".join(counted) or "none recorded") + ".",
    ]
    forgotten = summary["forgotten"]
    if summary["new_places"]:
        lines.append("New places found: " + ", ".join(
            f"{md(name)} at frame {frame}"
            + (f" (forgotten at frame {forgotten[name]})" if name in forgotten else "")
            for name, frame in summary["new_places"].items()) + ".")
    if forgotten:
        why = {True: "false alarms of the novelty test (the segment each was found on ended "
                     "labeled as another place)",
               False: "every place found, under `--forget-new-places`"}.get(
            summary.get("keep_new_places"),
            "false alarms of the novelty test, or every place found under "
            "`--forget-new-places`")
        lines.append(f"{len(forgotten)} place(s) forgotten at their segment's end: {why}.")
    if "map" in summary:
        lines += ["", map_cell_table(summary["map"])]
    return "\n".join(lines)


def map_cell_table(cells: dict) -> str:
    """Markdown of a map's cells per label (:func:`map_cells`)."""
    names = list(dict.fromkeys([*cells["labels"], *cells["labels_no_crf"]]))
    dropped = cells.get("dropped_labels")
    return "\n".join([
        f"| map ({cells['cells_viewed']} viewed cells) | cells with CRF | "
        "cells, accumulation alone |", "|---|---|---|",
        *(f"| {md(name)} | {cells['labels'].get(name, 0)} | "
          f"{cells['labels_no_crf'].get(name, 0)} |" for name in names),
        *([f"\nThe map leaves out the labels {', '.join(map(md, dropped))} (`pliss map "
           "--drop-label`)."]
          if dropped else [])])
