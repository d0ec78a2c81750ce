"""``pliss eval``: score a RUN (and optionally its labeled map) against ground truth."""

from __future__ import annotations

import argparse
import json
import math
from collections import Counter
from pathlib import Path

import numpy as np

from pliss.cli.types import non_negative_int
from pliss.io.run import read_run
from pliss.io.sequence import Sequence
from pliss.places.frames import ROOM_LABEL_PREFIX, TRANSITION


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sequence", metavar="SEQUENCE", help="Sequence with ground truth")
    parser.add_argument("run", metavar="RUN", help="RUN folder (pliss run)")
    parser.add_argument("mapdir", metavar="MAPDIR", nargs="?", help="map folder (pliss map)")
    parser.add_argument("--margin", type=non_negative_int, default=20,
                        help="change-point tolerance in frames (default 20, as the paper)")
    parser.add_argument("--json", action="store_true", help="print the metrics as JSON")


def room_categories(sequence: Sequence) -> dict[str, str]:
    """``room-<id>`` -> the category most of the room's non-transition frames carry."""
    votes: dict[str, Counter] = {}
    for room, category in zip(sequence.room_ids, sequence.categories, strict=True):
        if category != TRANSITION and room >= 0:
            votes.setdefault(f"{ROOM_LABEL_PREFIX}{int(room)}", Counter())[str(category)] += 1
    return {room: counter.most_common(1)[0][0] for room, counter in votes.items()}


def untrained_frames(run_path, sequence: Sequence, n: int):
    """``(scored, left_out)``: the frames ``(n,)`` bool to score and how many were left out
    because the RUN's model was trained on them (its ``model.json`` lists this Sequence
    among its sources: every ``every``-th frame from 0, as ``pliss train`` takes them, those
    of a room only when it trained rooms); all frames and None when it was not (or the run
    is unsupervised), all frames and a note when that cannot be told from here (the model
    not found, a source named relative to another working folder, no ``every``)."""
    from pliss.io.run import read_run_settings
    from pliss.io.text import JSON_ERRORS, read_text
    from pliss.validation import same_path

    scored = np.ones(n, bool)
    settings = read_run_settings(run_path)
    model = settings.get("model")
    if not isinstance(model, str):
        return scored, None
    if not (Path(model) / "model.json").is_file():
        return scored, f"unknown: the run's model {model} is not found from here"
    try:
        meta = json.loads(read_text(Path(model) / "model.json"))
    except JSON_ERRORS as exc:
        return scored, f"unknown: the run's model {model} has no readable model.json ({exc})"
    meta = (meta.get("meta") if isinstance(meta, dict) else None) or {}
    if not isinstance(meta, dict):
        return scored, f"unknown: the run's model {model} has no meta in its model.json"
    listed = meta.get("sources")
    sources = [s for s in listed if isinstance(s, str)] if isinstance(listed, list) else []
    if not any(same_path(s, sequence.path) for s in sources):
        unsure = [s for s in sources if not Path(s).is_absolute() and not Path(s).exists()]
        if unsure:
            return scored, (f"unknown: the model names sources relative to the folder it was "
                            f"trained in ({', '.join(unsure[:3])}), not found from here")
        return scored, None
    every = meta.get("every")
    if isinstance(every, bool) or not isinstance(every, int) or every < 1:
        return scored, f"unknown: the model's meta.every is {every!r}, not a frame step"
    taken = np.arange(0, n, every)
    if meta.get("label_by") == "room":  # rooms train on their frames only
        taken = taken[sequence.room_ids[taken] >= 0]
    scored[taken] = False
    return scored, int((~scored).sum())


def clean_json(value):
    """``value`` with NaN floats as None (JSON has no NaN), through dicts and lists."""
    if isinstance(value, dict):
        return {k: clean_json(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [clean_json(v) for v in value]
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def evaluate(sequence_path, run_path, mapdir=None, *, margin: int = 20) -> dict:
    """Every metric of ``pliss eval`` as one dict (the ``--json`` output)."""
    from pliss.eval.runs import evaluate_labels
    from pliss.pipeline.online import read_posterior, run_by_segments

    sequence = Sequence(sequence_path)
    recorded = read_run(run_path)
    segmentation = read_posterior(run_path, "changepoints")
    scored, trained_on = untrained_frames(run_path, sequence, len(recorded.frames))
    report = evaluate_labels(recorded, sequence, margin=margin, segmentation=segmentation,
                             scored_frames=scored)
    if trained_on is not None:
        report["training_frames_left_out"] = trained_on
    if segmentation is not None:
        by_segments = evaluate_labels(
            run_by_segments(recorded, segmentation, source=str(run_path)), sequence,
            margin=margin, scored_frames=scored)
        report["by_segments"] = {key: by_segments[key]
                                 for key in ("labeling_accuracy", "per_category",
                                             "category_average", "mapping", "discovered")
                                 if key in by_segments}
    if mapdir is not None:
        from pliss.eval.maps import evaluate_map

        rooms = room_categories(sequence)
        rename = {label: rooms.get(room, room) for label, room in report["mapping"].items()}
        rename.update({name: rooms[name] for name in recorded.label_names if name in rooms})
        report["map"] = evaluate_map(sequence, recorded, mapdir, rename=rename)
    return report


def _per_category(accuracies: dict) -> str:
    return ", ".join(f"{k} {_share(v)}" for k, v in accuracies.items())


def _discovered(found: dict) -> str:
    return (f"discovered labels: {found['labels']} for {found['rooms']} rooms; purity "
            f"{_share(found['purity'])}, inverse purity {_share(found['inverse_purity'])}, "
            f"the largest label {_share(found['largest_share'])} of the frames")


def format_text(report: dict) -> str:
    """The metrics as a few human-readable lines."""
    scored = [report["changepoints"]]
    online = report.get("changepoints_online")
    if online is not None and online["source"] != scored[0]["source"]:
        scored.append(online)  # the segmentation is scored first, the online detections next
    lines = [
        f"mode {report['mode']}, {report['frames']} frames"
        + ("" if report["complete"] else
           f" (run incomplete: {report['frames']} of {report['sequence_frames']} frames)"),
        *(f"change points ({cp['source']})" if cp["correct"] is None else
          f"change points ({cp['source']}, ±{cp['margin']} frames): correct {cp['correct']}, "
          f"false positive {cp['false_positive']}, false negative {cp['false_negative']}, "
          + ("no true change point" if math.isnan(cp["percent"]) else f"{cp['percent']:.1f}%")
          for cp in scored),
        f"labeling accuracy {_share(report['labeling_accuracy'])}"
        + _left_out(report.get("training_frames_left_out")),
        "per category: " + (_per_category(report["per_category"]) or "no frame scored")
        + f"; average {_share(report['category_average'])}",
    ]
    if "discovered" in report:
        lines.append(_discovered(report["discovered"]))
    if "by_segments" in report:
        segments = report["by_segments"]
        lines.append(f"read by segments after the run: labeling accuracy "
                     f"{_share(segments['labeling_accuracy'])}; per category: "
                     + (_per_category(segments["per_category"]) or "no frame scored")
                     + f"; average {_share(segments['category_average'])}")
        if "discovered" in segments:
            lines.append("read by segments, " + _discovered(segments["discovered"]))
    if report.get("untrained_as_transition"):
        lines.append("scored as transition (the model has no place for them): "
                     + ", ".join(report["untrained_as_transition"]))
    if "map" in report:
        m = report["map"]
        lines.append(f"map ({m['cells_viewed']} viewed cells): CRF {_share(m['accuracy'])}, "
                     f"no CRF {_share(m['accuracy_no_crf'])}, trajectory baseline "
                     f"{_share(m['trajectory_baseline'])} (spread to the nearest viewed "
                     f"cells {_share(m['trajectory_nearest'])})")
        if "unentered" in m:
            u = m["unentered"]
            lines.append(f"never-entered rooms ({u['cells_viewed']} cells): CRF "
                         f"{_share(u['accuracy'])}, baseline "
                         f"{_share(u['trajectory_baseline'])} (spread "
                         f"{_share(u['trajectory_nearest'])})")
    return "\n".join(lines)


def _share(value: float | None) -> str:
    """A share as a percentage; ``n/a`` where nothing was scored."""
    return "n/a" if value is None or math.isnan(value) else f"{100 * value:.1f}%"


def _left_out(left_out) -> str:
    if left_out is None:
        return ""
    if isinstance(left_out, str):
        return f" (frames the model was trained on, if any: {left_out})"
    return f" over the frames the model was not trained on ({left_out} left out)"


def run(args: argparse.Namespace) -> int:
    report = evaluate(args.sequence, args.run, args.mapdir, margin=args.margin)
    print(json.dumps(clean_json(report), indent=2) if args.json else format_text(report))
    return 0
