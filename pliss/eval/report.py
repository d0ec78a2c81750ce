"""Figures and a Markdown report of a run: the Figure-1-like strip, labeled maps, tables.

* :func:`strip_figure`: thumbnails along the sequence (when it has images), the ground-truth
  labeling (when the Sequence has one), PLISS's maximum-likelihood labeling and the
  run-length posterior as a heat map (from the run's
  ``posterior.npz`` triplets; without them the MAP run length is drawn) - the layout of
  Figure 1 / Figure 6 of the PLISS paper;
* :func:`map_figure`: ground truth (when the Sequence has a label grid), the accumulated
  labels (no CRF) and the CRF's, one legend;
* :func:`write_report`: ``report.md`` with the metric tables and the figures beside it.
"""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.patheffects import Normal, Stroke

from pliss.io.atomic import atomic_path, write_text
from pliss.io.run import Run
from pliss.io.sequence import Sequence
from pliss.io.text import markdown_text as md
from pliss.maps.outputs import (
    OCCUPIED,
    UNMATCHED,
    label_colours,
    occupied_cells,
    report_categories,
)
from pliss.maps.outputs import UNVIEWED as UNLABELED

_OUTLINED = [Stroke(linewidth=2.0, foreground="black"), Normal()]


def _bar(ax, labels, colours, title: str) -> None:
    rgb = np.array([[colours.get(str(label), UNLABELED) for label in labels]])
    ax.imshow(rgb, aspect="auto", interpolation="nearest")
    ax.set_yticks([])
    ax.set_ylabel(title, rotation=0, ha="right", va="center")
    ax.set_xticks([])


def strip_figure(sequence: Sequence, run: Run, out: str | os.PathLike, *,
                 scored_labels=None, segment_labels=None,
                 posterior: np.ndarray | None = None, n_thumbnails: int = 10) -> Path:
    """The Figure-1-like strip of a run, as a PNG.

    Parameters
    ----------
    sequence, run
        The Sequence (frames, and its ground truth when it has ``labels.csv``) and its RUN.
    out : path-like
        PNG path.
    scored_labels : (T,) str, optional
        Labels to draw for PLISS (e.g. discovered labels renamed to what they were matched
        to); default the run's MAP labels.
    segment_labels : (T,) str, optional
        The run read by segments (:func:`pliss.pipeline.online.read_run_by_segments`), drawn
        as a row of its own below PLISS's.
    posterior : (K, 3) float, optional
        ``(t, run_length, probability)`` triplets of the run-length posterior.
    n_thumbnails : int
    """
    n = len(run.frames)
    # A recording without labels (a real one) has no ground-truth row and no true changes.
    truth = sequence.categories[:n].astype(str) if sequence.has("labels.csv") else None
    predicted = np.asarray(run.labels if scored_labels is None else scored_labels).astype(str)
    bars = ([] if truth is None else [("ground truth", truth)]) + [("PLISS (ML)", predicted)]
    if segment_labels is not None:
        bars.append(("read by segments", np.asarray(segment_labels).astype(str)))
    drawn = np.concatenate([labels for _, labels in bars])
    colours = label_colours(drawn, categories=report_categories(sequence))
    thumbnails = int(sequence.has_frames)  # a Sequence of features alone has no images
    fig = plt.figure(figsize=(12, 5.2 + 0.3 * (len(bars) - 2) - 1.3 * (1 - thumbnails)))
    grid = fig.add_gridspec(thumbnails + len(bars) + 1, n_thumbnails,
                            height_ratios=[*[1.2] * thumbnails, *[0.25] * len(bars), 1.6],
                            hspace=0.15)
    if thumbnails:
        for k, frame in enumerate(np.linspace(0, n - 1, n_thumbnails).round().astype(int)):
            ax = fig.add_subplot(grid[0, k])
            ax.imshow(sequence.read_frame(int(frame)))
            ax.set_title(f"{frame}", fontsize=7)
            ax.axis("off")
    for row, (title, labels) in enumerate(bars, start=thumbnails):
        _bar(fig.add_subplot(grid[row, :]), labels, colours, title)
    ax = fig.add_subplot(grid[thumbnails + len(bars), :])
    if posterior is not None and len(posterior):
        top = int(max(posterior[:, 1].max(), 1)) + 1
        image = np.zeros((top, n))
        t, r = posterior[:, 0].astype(int), posterior[:, 1].astype(int)
        inside = t < n
        image[r[inside], t[inside]] = posterior[inside, 2]
        heat = ax.imshow(np.log10(image + 1e-4), aspect="auto", origin="lower", cmap="magma",
                         interpolation="nearest", extent=(-0.5, n - 0.5, -0.5, top - 0.5))
        ax.set_ylabel("run length")
        fig.colorbar(heat, cax=ax.inset_axes([1.01, 0.0, 0.012, 1.0]),
                     label="log10 posterior")
    else:
        ax.plot(np.arange(n), run.map_run_length, lw=1)
        ax.set_ylabel("MAP run length")
    changes = [] if truth is None else np.flatnonzero(truth[1:] != truth[:-1]) + 1
    for change in changes:
        ax.axvline(change, color="cyan", lw=0.5, alpha=0.6)
    ax.set_xlim(-0.5, n - 0.5)
    ax.set_xlabel("frame")
    shown = set(drawn.tolist())
    handles = [Patch(color=c, label=name) for name, c in colours.items() if name in shown]
    if truth is not None:
        handles.append(Line2D([], [], color="cyan", lw=1.0, label="true change"))
    bottom = 0.88 / fig.get_size_inches()[1]  # inches for the axis label and the legend
    fig.subplots_adjust(left=0.12, right=0.93, top=0.95, bottom=_legend(fig, handles, bottom))
    return _save(fig, out)


def _grid_rgb(labels: np.ndarray, names, colours) -> np.ndarray:
    table = np.array([*(colours.get(str(n), UNLABELED) for n in names), UNLABELED])
    return table[np.where(labels >= 0, labels, len(names))]


def _crf_title(by_region) -> str:
    """What a map's final labels are: the CRF's, or those read by the map's regions."""
    return "with CRF, read by region" if by_region else "with CRF"


def map_figure(sequence: Sequence, map_labels: dict, out: str | os.PathLike, *,
               rename: dict | None = None, draw_truth: bool = True) -> Path:
    """Ground truth, accumulation alone and the CRF's labels side by side, as a PNG.

    ``map_labels`` is :func:`pliss.eval.maps.read_map_labels`'s dict; ``rename`` translates
    discovered labels to the categories they were matched to. The ground truth is drawn
    when ``draw_truth`` and the Sequence has a label grid; otherwise every label as itself.
    """
    rename = dict(rename or {})
    truth = sequence.label_grid if draw_truth and sequence.has("label_grid.npz") else None
    # Labels that are no category (discovered, unmatched) share one colour and legend entry;
    # without a label grid (a real recording) every label is drawn as itself.
    names = [n if truth is None else
             rename.get(n, n) if rename.get(n, n) in truth.names else UNMATCHED
             for n in map_labels["names"]]
    colours = label_colours(names, categories=report_categories(sequence))
    geometry = map_labels["geometry"]
    extent = (geometry.origin[0], geometry.origin[0] + geometry.shape[1] * geometry.resolution,
              geometry.origin[1], geometry.origin[1] + geometry.shape[0] * geometry.resolution)
    panels = ([] if truth is None else
              [("ground truth", _grid_rgb(truth.labels, truth.names, colours))]) + [
        ("accumulated (no CRF)", _grid_rgb(map_labels["accumulated_labels"], names, colours)),
        (_crf_title(map_labels.get("by_region")), _grid_rgb(map_labels["labels"], names,
                                                            colours))]
    fig, axes = plt.subplots(1, len(panels), figsize=(4.4 * len(panels) - 0.2, 4.6))
    occupied = occupied_cells(sequence, geometry)
    for ax, (title, rgb) in zip(axes, panels, strict=True):
        if occupied is not None:
            rgb = rgb.copy()
            rgb[occupied] = OCCUPIED
        ax.imshow(rgb, origin="lower", extent=extent, interpolation="nearest")
        ax.plot(sequence.poses[:, 0], sequence.poses[:, 1], color="white", lw=0.6,
                path_effects=_OUTLINED)
        ax.set_title(title)
        ax.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    # The legend names what is drawn: labels of some panel's cells, then the rest.
    shown = set() if truth is None else {
        truth.names[k] for k in np.unique(truth.labels[truth.labels >= 0])}
    for key in ("accumulated_labels", "labels"):
        cells = map_labels[key]
        shown |= {names[k] for k in np.unique(cells[cells >= 0])}
    handles = [Patch(color=colours[n], label=n) for n in colours if n in shown]
    handles.append(Patch(color=UNLABELED,
                         label="unviewed" if truth is None else "unviewed / no room"))
    if occupied is not None:
        handles.append(Patch(color=OCCUPIED, label="occupied"))
    handles.append(Line2D([], [], color="white", lw=1.2, path_effects=_OUTLINED,
                          label="trajectory"))
    fig.subplots_adjust(left=0.05, right=0.99, top=0.93, bottom=_legend(fig, handles, 0.2),
                        wspace=0.15)
    return _save(fig, out)


def _legend(fig, handles, bottom: float) -> float:
    """One legend below the axes, in rows of at most 8 entries; returns the axes' bottom
    margin with room for its rows (a run of many found labels has many)."""
    rows = -(-len(handles) // 8)
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 8), fontsize=8,
               frameon=False)
    extra = 0.035 * (rows - 1)
    if extra:  # grow the figure so the axes keep their height
        width, height = fig.get_size_inches()
        fig.set_size_inches(width, height * (1.0 + extra))
    return min(bottom + extra, 0.6)


def _save(fig, out) -> Path:
    out = Path(out)
    with atomic_path(out, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
    return out


def _percent(value) -> str:
    return "n/a" if value is None or (isinstance(value, float) and np.isnan(value)) \
        else f"{100 * value:.1f}"


def _count(value) -> str:
    return "-" if value is None else str(value)


def _changepoint_rows(report: dict) -> list[dict]:
    rows = [report["changepoints"]]
    online = report.get("changepoints_online")
    if online is not None and online["source"] != rows[0]["source"]:
        rows.append(online)
    return rows


def _changepoint_counts(row: dict) -> list[tuple[str, dict]]:
    """A change-point row's one-to-one counts and, when the report has them, the paper's."""
    paper = row.get("as_the_paper")
    return [("", row)] + ([(", any detection within the margin (as the paper)", paper)]
                          if paper is not None else [])


def metric_tables(report: dict) -> str:
    """Markdown tables of one :func:`pliss.cli.eval.evaluate` report."""
    cp = report["changepoints"]
    lines = [
        f"Mode: **{report['mode']}**, {report['frames']} frames"
        + ("." if report.get("complete", True) else " (the run is incomplete: it stopped "
           "there)."), "",
        f"| change points (±{cp['margin']} frames) | correct | false positive | "
        "false negative | % correct |", "|---|---|---|---|---|",
        *(f"| PLISS, {c['source']}{how} | {_count(m['correct'])} | "
          f"{_count(m['false_positive'])} | {_count(m['false_negative'])} | "
          f"{_percent(None if m['percent'] is None else m['percent'] / 100)} |"
          for c in _changepoint_rows(report)
          for how, m in _changepoint_counts(c)),
        "",
    ]
    accuracy = f"Frame labeling accuracy: **{_percent(report['labeling_accuracy'])} %**"
    segments = report.get("by_segments")
    if segments is None:
        lines += [accuracy, "", "| category | accuracy (%) |", "|---|---|",
                  *(f"| {md(k)} | {_percent(v)} |" for k, v in report["per_category"].items()),
                  f"| average over the categories | {_percent(report['category_average'])} |"]
    else:
        lines += [
            f"{accuracy} online, **{_percent(segments['labeling_accuracy'])} %** read by "
            "segments after the run (every frame labeled from its whole segment of the MAP "
            "segmentation).", "",
            "| category | online (%) | read by segments (%) |", "|---|---|---|",
            *(f"| {md(k)} | {_percent(v)} | {_percent(segments['per_category'].get(k))} |"
              for k, v in report["per_category"].items()),
            f"| average over the categories | {_percent(report['category_average'])} | "
            f"{_percent(segments.get('category_average'))} |"]
    if "discovered" in report:
        found = report["discovered"]
        lines += ["", f"Discovered labels: {found['labels']} for {found['rooms']} rooms; purity "
                  f"{_percent(found['purity'])} % (below 100 when a label takes several rooms), "
                  f"inverse purity {_percent(found['inverse_purity'])} % (below 100 when a room "
                  f"is split), the "
                  f"largest label {_percent(found['largest_share'])} % of the frames."]
    if report.get("untrained_as_transition"):
        lines += ["", "Scored as `transition` (the model has no place for them): "
                  + ", ".join(map(md, report["untrained_as_transition"])) + "."]
    if "map" in report:
        m = report["map"]
        lines += ["", f"| map ({m['cells_viewed']} viewed cells) | accuracy (%) |", "|---|---|",
                  f"| {_crf_title(m.get('by_region'))} | {_percent(m['accuracy'])} |",
                  f"| accumulation alone | {_percent(m['accuracy_no_crf'])} |",
                  f"| trajectory baseline (the robot's own cells) | "
                  f"{_percent(m['trajectory_baseline'])} |",
                  f"| trajectory baseline spread to the nearest viewed cells | "
                  f"{_percent(m['trajectory_nearest'])} |"]
        if "unentered" in m:
            u = m["unentered"]
            lines += [f"| never-entered rooms, CRF ({u['cells_viewed']} cells) | "
                      f"{_percent(u['accuracy'])} |",
                      f"| never-entered rooms, baseline | {_percent(u['trajectory_baseline'])} |",
                      f"| never-entered rooms, baseline spread | "
                      f"{_percent(u['trajectory_nearest'])} |"]
        lines += ["", f"| class | map accuracy, {_crf_title(m.get('by_region'))} (%) |",
                  "|---|---|",
                  *(f"| {md(k)} | {_percent(v)} |" for k, v in m["per_class"].items())]
    return "\n".join(lines)


def write_report(out: str | os.PathLike, sections: list[tuple[str, str]], *,
                 title: str = "PLISS report") -> Path:
    """``out/report.md`` from ``(heading, markdown body)`` sections (figures by file name)."""
    out = Path(out)
    text = [f"# {title}", ""]
    for heading, body in sections:
        text += [f"## {heading}", "", body, ""]
    write_text(out / "report.md", "\n".join(text))
    return out / "report.md"
