"""A RUN's section of a report: its metrics, its Figure-1-like strip and its labeled map.

:func:`run_section` evaluates a RUN against its Sequence's ground truth (as ``pliss eval``),
writes ``metrics[-NAME].json``, ``strip[-NAME].png`` and, given the RUN's map,
``map[-NAME].png``, and returns the Markdown that shows them. A Sequence without labels (a
real recording) gets the same figures without ground truth and what the run found in place of
scores (:mod:`pliss.eval.found`). ``pliss demo`` writes one section for each of its runs;
``pliss report`` one for the RUN it is given.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from pliss.io.atomic import write_text
from pliss.io.run import read_run, read_run_settings
from pliss.io.sequence import Sequence
from pliss.places.frames import NEW_PLACE_PREFIX, TRANSITION


def run_section(sequence_path: str | os.PathLike, run_dir: str | os.PathLike,
                out: str | os.PathLike, *, map_dir: str | os.PathLike | None = None,
                name: str | None = None) -> tuple[str, dict]:
    """Evaluate a RUN and draw its figures into the folder ``out``.

    Parameters
    ----------
    sequence_path, run_dir : path-like
        The Sequence and the RUN made from it. Without ``labels.csv`` nothing is scored.
    out : path-like
        An existing folder the files are written to.
    map_dir : path-like, optional
        The RUN's map (``pliss map``), scored and drawn before and after the CRF.
    name : str, optional
        Suffix of the file names (``strip-NAME.png``); none without it.

    Returns
    -------
    body : str
        Markdown: the figures (by file name) and the metric tables.
    report : dict
        What ``pliss eval --json`` prints; without ground truth,
        :func:`pliss.eval.found.summarise_run`'s counts.
    """
    from pliss.cli.eval import clean_json, evaluate, room_categories
    from pliss.eval.found import map_cell_table, map_cells
    from pliss.eval.maps import read_run_map
    from pliss.eval.report import map_figure, metric_tables, strip_figure
    from pliss.pipeline.online import read_posterior, run_by_segments

    out = Path(out)
    suffix = f"-{name}" if name else ""
    sequence = Sequence(sequence_path)
    if not sequence.has("labels.csv"):
        return _found_section(sequence, run_dir, out, map_dir, suffix)
    # Frame labels without a label grid (an import with --labels): the frames are scored,
    # the map drawn and its cells counted.
    scored_map = map_dir if sequence.has("label_grid.npz") else None
    report = evaluate(sequence_path, run_dir, scored_map)
    recorded = read_run(run_dir)
    rooms = room_categories(sequence)
    # A recognition run's rooms are drawn as their categories, as found places are.
    rename = {**rooms, **_renaming(report["mapping"], rooms)}
    segmentation = read_posterior(run_dir, "changepoints")
    segment_labels = None
    if segmentation is not None and "by_segments" in report:
        by_segments = run_by_segments(recorded, segmentation, source=str(run_dir))
        segment_labels = _as_categories(
            by_segments.labels, {**rooms, **_renaming(report["by_segments"]["mapping"], rooms)})
    strip_figure(sequence, recorded, out / f"strip{suffix}.png",
                 scored_labels=_as_categories(recorded.labels, rename),
                 segment_labels=segment_labels, posterior=read_posterior(run_dir))
    figures = f"![strip](strip{suffix}.png)\n\n"
    tables = metric_tables(report)
    if map_dir is not None:
        map_labels = read_run_map(sequence, recorded, map_dir)
        map_figure(sequence, map_labels, out / f"map{suffix}.png", rename=rename)
        figures += f"![map](map{suffix}.png)\n\n"
        if scored_map is None:
            counts = map_cells(map_labels)
            report["map_cells"] = counts
            tables += "\n\nThe map is not scored (the Sequence has no label_grid.npz).\n\n" + \
                map_cell_table(counts)
    write_text(out / f"metrics{suffix}.json",
               json.dumps(clean_json(report), indent=2, default=str))
    return figures + tables, report


def _found_section(sequence: Sequence, run_dir, out: Path, map_dir, suffix: str):
    """:func:`run_section` of a Sequence without labels: the figures, and what was found."""
    from pliss.eval.found import found_tables, summarise_run
    from pliss.eval.maps import read_run_map
    from pliss.eval.report import map_figure, strip_figure
    from pliss.eval.runs import check_run_frames
    from pliss.pipeline.online import read_posterior, run_by_segments

    recorded = read_run(run_dir)
    check_run_frames(recorded, sequence)
    map_labels = None if map_dir is None else read_run_map(sequence, recorded, map_dir)
    segmentation = read_posterior(run_dir, "changepoints")
    keep = read_run_settings(run_dir).get("keep_new_places")
    report = summarise_run(recorded, segmentation, map_labels, sequence_frames=sequence.n_frames,
                           keep_new_places=keep if isinstance(keep, bool) else None)
    write_text(out / f"metrics{suffix}.json", json.dumps(report, indent=2))
    segment_labels = None if segmentation is None else \
        run_by_segments(recorded, segmentation, source=str(run_dir)).labels
    strip_figure(sequence, recorded, out / f"strip{suffix}.png", segment_labels=segment_labels,
                 posterior=read_posterior(run_dir))
    figures = f"![strip](strip{suffix}.png)\n\n"
    if map_labels is not None:
        map_figure(sequence, map_labels, out / f"map{suffix}.png", draw_truth=False)
        figures += f"![map](map{suffix}.png)\n\n"
    return figures + found_tables(report), report


def _renaming(mapping: dict, rooms: dict) -> dict:
    """Discovered label -> the category of the room it was matched to (``mapping``: label ->
    ``room-<id>``; ``rooms``: ``room-<id>`` -> category)."""
    return {label: rooms.get(room, room) for label, room in mapping.items()}


def _as_categories(labels, rename: dict) -> list[str]:
    """Labels as the strip draws them: renamed, an unmatched discovered label ``transition``."""
    return [rename.get(label, TRANSITION if label.startswith(NEW_PLACE_PREFIX) else label)
            for label in labels]
