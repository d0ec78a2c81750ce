"""The maps of experiment 4 (map labeling paper VI), scored: each held-out home's PLISS
distributions mapped by every viewed-area sensor with and without the CRF beside the
trajectory-only baseline; the glass office's frame distributions made from the rendered
ground truth; and the paper's two datasets (:data:`PAPER_DATASETS`): the lab floor mapped by
laser and the glass office by visual SLAM, PLISS trained on generated buildings of their
categories, never on the test building (as the paper trained on images from the web). Loaded
by ``benchmarks/experiments.py``."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from pliss.cli.map import add_by_region, add_range_power, door_width_of
from pliss.cli.types import positive_number
from pliss.eval import frame_accuracy
from pliss.eval.maps import room_mask
from pliss.io.sequence import Sequence
from pliss.maps.baseline import spread_to_nearest, trajectory_baseline
from pliss.maps.label_map import grid_accuracy, label_map
from pliss.places.segments import segment_rows


def counted_wrong_if_unlabeled(labels, names, truth, mask, geometry=None) -> float:
    """Accuracy over ``mask`` where a cell left unlabeled counts as wrong (the baseline's)."""
    labels = np.where(mask & (labels < 0), len(names), labels)
    return 100 * grid_accuracy(labels, (*names, "\0none"), truth, mask=mask, geometry=geometry)


def map_scores(sequence: Sequence, distributions, names, sensor: str, *,
               adjacency=None, unentered: bool = False, **map_options) -> dict:
    """One run's map by ``sensor``: accuracy over the viewed cells with the CRF, with
    accumulation alone, the trajectory baseline's and the same spread to the nearest viewed
    cells (``spread``), %. ``distributions`` ``(T, L)`` are the
    run's per-frame label distributions over ``names`` (rows summing to 0: frames labeled no
    trained category, left out); ``adjacency`` ``(L, L)`` the CRF's label-adjacency costs
    (Potts when omitted). With ``unentered``, the same over the viewed cells of the rooms the
    robot never enters (``unentered_*``, and their count ``unentered_cells``);
    ``map_options``: :func:`pliss.maps.label_map.label_map`'s ``range_power``,
    ``resolution``, ``by_region`` and ``door_width`` (:func:`map_options`; with
    ``by_region`` the CRF's column is the map read by regions)."""
    totals = distributions.sum(axis=1)
    rows = totals > 1e-9
    frames = np.flatnonzero(rows)
    distributions = distributions[rows] / totals[rows, None]
    result = label_map(sequence, distributions, names, frames=frames, sensor=sensor,
                       adjacency=adjacency, **map_options)
    truth = sequence.label_grid
    viewed = result.view_counts > 0
    baseline = trajectory_baseline(sequence.poses[frames], distributions,
                                   result.geometry).labels()
    spread = spread_to_nearest(baseline, viewed)  # the map a trajectory-only method draws
    masks = {"": viewed}
    if unentered:
        masks["unentered_"] = viewed & unentered_mask(sequence, result.geometry)
    scores = {}
    grid = {"geometry": result.geometry}  # a coarser map scored on the label grid's cells
    for prefix, mask in masks.items():
        scores |= {
            f"{prefix}crf": 100 * grid_accuracy(result.labels, names, truth, mask=mask, **grid),
            f"{prefix}no_crf": 100 * grid_accuracy(result.accumulated_labels, names, truth,
                                                   mask=mask, **grid),
            f"{prefix}baseline": counted_wrong_if_unlabeled(baseline, names, truth, mask,
                                                            **grid),
            f"{prefix}spread": counted_wrong_if_unlabeled(spread, names, truth, mask, **grid),
        }
    if unentered:
        scores["unentered_cells"] = int(masks["unentered_"].sum())
    return scores


def add_map_options(parser) -> None:
    """Experiment 4's options of ``experiments.py``: ``pliss map``'s ``--range-power``,
    ``--resolution`` (as ``--map-resolution``), ``--by-region`` and ``--door-width``."""
    add_range_power(parser)
    parser.add_argument("--map-resolution", type=positive_number, default=None, metavar="M",
                        help="label-grid cell side of the maps, m, a whole multiple of the "
                             "homes' 5 cm maps (the paper's 0.2; default the map's own)")
    add_by_region(parser)


def map_options(args) -> dict:
    """:func:`map_scores`' ``map_options`` from :func:`add_map_options`' arguments."""
    return {"range_power": args.range_power, "resolution": args.map_resolution,
            "by_region": args.by_region, "door_width": door_width_of(args)}


def unentered_mask(sequence: Sequence, geometry) -> np.ndarray:
    """Cells ``(H, W)`` of the rooms the Sequence marks never entered."""
    mask = np.zeros(geometry.shape, bool)
    for room in sequence.rooms:
        if room.get("enterable", True) is False:
            mask |= room_mask(room, geometry)
    return mask


def experiment_maps(homes, outputs, **map_options) -> dict:
    """Per sensor, a table cell: :func:`map_scores` averaged over the homes whose run labeled
    a trained category. ``homes``: the Sequences' paths; ``outputs``: per home, the trained
    names ``(L,)`` and the run's distributions ``(T, L)`` over them."""
    scores = {}
    for sensor in ("laser", "vslam", "vslam-fan"):
        rows = [map_scores(Sequence(path), d, names, sensor, **map_options)
                for path, (names, d) in zip(homes, outputs, strict=True) if d.sum() > 1e-9]
        cell = " / ".join(f"{np.mean([r[k] for r in rows]):.1f}" for k in rows[0]) if rows else ""
        scores[sensor] = ("none: no frame labeled a trained category" if not rows else cell + (
            "" if len(rows) == len(homes) else f" ({len(rows)} of {len(homes)} homes mapped)"))
    return scores


def viewed_distributions(sequence: Sequence, *, noise: float, seed: int):
    """Per-frame shares of the pixels showing each room category (every room's category,
    entered or not), with ``noise`` of the frames replaced by certainty in a wrong one."""
    rooms = sequence.rooms
    names = tuple(sorted({room["category"] for room in rooms}))
    category = {int(room["id"]): names.index(room["category"]) for room in rooms}
    fractions, room_ids = sequence.viewed
    distributions = np.zeros((sequence.n_frames, len(names)))
    for r, room_id in enumerate(room_ids):
        distributions[:, category[int(room_id)]] += fractions[:, r]
    frames = np.flatnonzero(distributions.sum(axis=1) > 0)
    distributions = distributions[frames] / distributions[frames].sum(axis=1, keepdims=True)
    rng = np.random.default_rng(seed)
    hit = np.flatnonzero(rng.random(len(frames)) < noise)
    wrong = (distributions[hit].argmax(axis=1) + rng.integers(1, len(names), hit.size)) \
        % len(names)
    distributions[hit] = 0.0
    distributions[hit, wrong] = 1.0
    return distributions, frames, names


def glass_scores(sequence: Sequence, *, noise: float, seed: int, **map_options) -> dict:
    """The glass office's never-entered rooms mapped from :func:`viewed_distributions` with
    the laser viewed area (:func:`map_scores`): viewed cells, accuracy with the CRF, the
    baseline's and the baseline spread's, %."""
    distributions, frames, names = viewed_distributions(sequence, noise=noise, seed=seed)
    every_frame = np.zeros((sequence.n_frames, len(names)))
    every_frame[frames] = distributions  # frames showing no room stay empty rows, left out
    scores = map_scores(sequence, every_frame, names, "laser", unentered=True, **map_options)
    return {"cells": scores["unentered_cells"], "crf": scores["unentered_crf"],
            "baseline": scores["unentered_baseline"], "spread": scores["unentered_spread"]}


class PaperDataset(NamedTuple):
    """One of the map paper's datasets made in simworld: the shipped ``scene`` toured and
    mapped by ``sensor``; PLISS trained on ``TRAINING_BUILDINGS`` generated buildings whose
    rooms besides the corridor are ``rooms`` (strips ``depth`` m deep; ``widths``: width
    ranges replacing ``simworld.generate.ROOM_WIDTHS``'), on the frames of the ``trained``
    categories;
    the CRF's costs between labels ``adjacent_costs`` (Potts 1 elsewhere); ``paper``: PLISS
    alone / the map with the CRF / without, %."""

    scene: str
    sensor: str
    rooms: tuple[str, ...]
    depth: tuple[float, float]
    widths: dict[str, tuple[float, float]]
    trained: tuple[str, ...]
    adjacent_costs: dict[tuple[str, str], float]
    paper: str


PAPER_DATASETS = {
    # Sec. VI: the Albert-B lab floor (labs, a corridor, a printer room) on its laser map,
    # "no label adjacency cost since there are only three labels".
    "lab floor, laser": PaperDataset(
        "albert_b_lab", "laser", ("lab", "lab", "printer_room", "lab", "lab"), (5.0, 7.0), {},
        ("corridor", "lab", "printer_room"), {}, "91.3 / 95.5 / 92.8"),
    # Sec. VI: an office on a visual-SLAM map, meeting rooms only looked into; its office
    # area is open-plan, so the training offices are too (not a home's study); the CRF
    # penalises a kitchen next to a meeting room or the lobby (the paper gives no value).
    "glass office, visual SLAM": PaperDataset(
        "glass_office", "vslam", ("lobby", "office", "meeting_room", "kitchen", "office",
                                  "meeting_room"), (5.0, 8.0), {"office": (6.0, 10.0)},
        ("kitchen", "lobby", "meeting_room", "office"),
        {("kitchen", "meeting_room"): 2.0, ("kitchen", "lobby"): 2.0}, "79 / 90.3 / 86.1"),
}
TRAINING_BUILDINGS = 4
"""Generated buildings whose frames train each dataset's place models."""


def adjacency_matrix(names, costs: dict[tuple[str, str], float]) -> np.ndarray:
    """Potts ``(L, L)`` over ``names`` with ``costs`` set for the named pairs (both ways)."""
    matrix = 1.0 - np.eye(len(names))
    for (a, b), cost in costs.items():
        i, j = names.index(a), names.index(b)
        matrix[i, j] = matrix[j, i] = cost
    return matrix


def paper_dataset_scores(root, preset: str, kind: str, args, *, generate, features, train,
                         run, buildings: int = TRAINING_BUILDINGS, **map_options) -> dict:
    """Per dataset of :data:`PAPER_DATASETS` and reading of the run ("online", "by
    segments"): PLISS's accuracy over the test frames of the trained categories (a found
    place counts wrong) and :func:`map_scores` of its distributions, %.

    ``generate(root, seed, preset=, scene=, **generate_home_options)`` renders a Sequence (a
    whole tour of a training building, so every room is seen);
    ``features(paths, kind, seed, codebook_homes=)`` gives each one's histograms, categories
    and rooms (a codebook learned on the training buildings only); ``train(histograms,
    categories, groups)`` fits and calibrates place models; ``run(histograms, places)``
    labels a stream (labels, change points, frame results). A reading that labels no frame a
    trained category has no map: ``{"pliss": ..., "unmapped": True}``. The same scores of
    :func:`oracle_distributions`' two labelings (no ``"pliss"``): what perfect labels map."""
    scores = {}
    for number, (title, dataset) in enumerate(PAPER_DATASETS.items()):
        paths = [generate(root, 200 + 10 * number + k, preset=preset, categories=dataset.rooms,
                          depth=dataset.depth, widths=dataset.widths) for k in range(buildings)]
        paths.append(generate(root, args.seed, preset=preset, scene=dataset.scene))
        data = features(paths, kind, args.seed, codebook_homes=paths[:-1])
        histograms = np.concatenate([d[0][::3] for d in data[:-1]])
        categories = np.concatenate([d[1][::3] for d in data[:-1]])
        groups = np.concatenate([np.full(len(d[0][::3]), k) for k, d in enumerate(data[:-1])])
        keep = np.isin(categories, dataset.trained)
        if missing := sorted(set(dataset.trained) - set(categories[keep])):
            raise RuntimeError(f"{title}: the training buildings' tours show no "
                               f"{', '.join(missing)}")
        places = train(histograms[keep], categories[keep], groups[keep])
        test, truth, _ = data[-1]
        labels, segmentation, results = run(test, places)
        names = list(places.names)
        distributions = np.array([r.distribution[:len(names)] for r in results])
        rows = segment_rows([r.map_run_length for r in results], segmentation)
        adjacency = adjacency_matrix(names, dataset.adjacent_costs)
        scored = np.isin(truth, dataset.trained)
        sequence = Sequence(paths[-1])
        unentered = any(room.get("enterable", True) is False for room in sequence.rooms)
        for reading, (read_labels, read) in {
                "online": (labels, distributions),
                "by segments": (labels[rows], distributions[rows])}.items():
            cell = {"unmapped": True}
            if read.sum() > 1e-9:
                cell = map_scores(sequence, read, names, dataset.sensor, adjacency=adjacency,
                                  unentered=unentered, **map_options)
            cell["pliss"] = 100 * frame_accuracy(truth[scored], read_labels[scored])
            scores[title, reading] = cell
        for reading, oracle in oracle_distributions(sequence, names).items():
            scores[title, reading] = map_scores(sequence, oracle, names, dataset.sensor,
                                                adjacency=adjacency, unentered=unentered,
                                                **map_options)
    return scores


def paper_dataset_cell(cell: dict) -> str:
    """One of :func:`paper_dataset_scores`' cells as the table prints it: PLISS's frames, then
    the map with the CRF / accumulated / the trajectory baseline / spread (and the same over
    never-entered rooms), %."""
    mapped = ("none: no frame labeled a trained category" if "unmapped" in cell
              else " / ".join(f"{cell[k]:.1f}" for k in ("crf", "no_crf", "baseline", "spread")))
    if "unentered_cells" in cell:
        mapped += (f"; never entered ({cell['unentered_cells']} cells, CRF / baseline / spread) "
                   + " / ".join(f"{cell['unentered_' + k]:.1f}"
                                for k in ("crf", "baseline", "spread")))
    frames = f"{cell['pliss']:.1f}" if "pliss" in cell else "-"
    return f"{frames}; {mapped}"


def oracle_distributions(sequence: Sequence, names) -> dict:
    """Two labelings of every frame for a dataset's map, one-hot over ``names`` (a frame of
    another category left out, a zero row): "oracle, where the robot is" (the frame's true
    category, what PLISS's frame accuracy scores) and "oracle, what the frame shows most"
    (the category of most of its rendered pixels, :func:`viewed_distributions`)."""
    names = list(names)
    position = (sequence.categories.astype(str)[:, None] == np.array(names)).astype(float)
    shares, frames, shown = viewed_distributions(sequence, noise=0.0, seed=0)
    most = np.array(shown)[shares.argmax(axis=1)]
    view = np.zeros_like(position)
    view[frames] = (most[:, None] == np.array(names)).astype(float)
    return {"oracle, where the robot is": position, "oracle, what the frame shows most": view}
