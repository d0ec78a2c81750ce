"""Training a :class:`~pliss.pipeline.ModelBundle` from labeled images.

A training source is either a Sequence with ``labels.csv`` (frames labeled by room category,
or by room for place recognition) or a folder holding one sub-folder of images per category
(``kitchen/``, ``office/``...). As the paper (Sec. VII.B): the codebook and the prior are
learned on the whole training set, the place models on every ``every``-th frame, and frames
labeled ``transition`` train no model; nor do the categories named ``untrained`` (the paper
trains the five VPC categories and treats every other frame as ``transition``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pliss.errors import PlissInputError
from pliss.features import FeatureExtractor, ImageSource, learn_codebook_from_images
from pliss.features.images import list_images
from pliss.features.registry import DEFAULT_MAX_SIDE, get_kind
from pliss.io import images as image_folders
from pliss.pipeline.bundle import ModelBundle
from pliss.places import fit_place_models
from pliss.places.frames import NEW_PLACE_PREFIX, ROOM_LABEL_PREFIX, TRANSITION
from pliss.places.novelty import calibrate_places
from pliss.validation import (
    SeedLike,
    as_generator,
    check_choice,
    check_distinct,
    check_label_names,
    check_positive,
)

LABEL_BY = ("category", "room")
DEFAULT_WORDS = 256  # the paper's codebook size


def room_label(room_id: int) -> str:
    """The place-recognition label of a room id (``room-3``)."""
    return f"{ROOM_LABEL_PREFIX}{int(room_id)}"


@dataclass(frozen=True)
class LabeledImages:
    """Images with one label each, drawn from one training source.

    Attributes
    ----------
    source : ImageSource
        Where the images are read from.
    indices : (N,) int
        Images of ``source`` used.
    labels : (N,) str
        Their labels.
    """

    source: ImageSource
    indices: np.ndarray
    labels: np.ndarray


def labeled_images(path: str | os.PathLike, *, every: int = 1,
                   label_by: str = "category") -> list[LabeledImages]:
    """Every ``every``-th labeled image of a Sequence or of a folder of category folders."""
    path = Path(path)
    every = int(check_positive(every, "--every", integer=True))
    check_choice(label_by, "label_by", LABEL_BY)
    if (path / "sequence.json").is_file():
        source = ImageSource(path)
        known = source.labels()
        if known is None:
            raise PlissInputError("training needs labels.csv (ground-truth labels)",
                                  source=str(path / "labels.csv"))
        categories, room_ids = known
        indices = np.arange(0, len(source), every)
        if label_by == "room":
            keep = indices[room_ids[indices] >= 0]
            labels = np.array([room_label(r) for r in room_ids[keep]], dtype=object)
        else:
            keep = indices
            labels = categories[keep].astype(object)
        return [LabeledImages(source, keep, labels)]
    if not path.is_dir():
        raise PlissInputError("expected a Sequence or a folder of category folders",
                              source=str(path))
    if label_by == "room":
        raise PlissInputError("--by room: needs Sequences (room ids come from labels.csv)",
                              source=str(path))
    folders = sorted(p for p in path.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not folders:
        raise PlissInputError("expected one sub-folder of images per category, found none",
                              source=str(path))
    check_label_names([folder.name for folder in folders], "category folders",
                      source=str(path))
    loose = image_folders.list_images(path)
    if loose:  # they would belong to no category
        raise PlissInputError(f"expected only category folders at the top, got {len(loose)} "
                              f"image(s), first {loose[0].name!r}", source=str(path))
    parts = []
    for folder in folders:
        nested = sorted(p.name for p in folder.iterdir() if p.is_dir()
                        and not p.name.startswith(".") and image_folders.list_images(p))
        if nested:  # their images would be left out
            raise PlissInputError(f"expected the category's images directly in its folder, got "
                                  f"sub-folder(s) of images {nested}", source=str(folder))
        list_images(folder)  # raises naming the folder when it holds no image
        source = ImageSource(folder)
        indices = np.arange(0, len(source), every)
        parts.append(LabeledImages(source, indices,
                                   np.array([folder.name] * len(indices), dtype=object)))
    return parts


def _check_spellings(parts) -> None:
    """Refuse categories whose names differ only in case (``Kitchen`` of one source,
    ``kitchen`` of another would train two places of one room kind)."""
    spellings: dict[str, dict[str, str]] = {}
    for part in parts:
        for name in dict.fromkeys(str(n) for n in part.labels):
            spellings.setdefault(name.casefold(), {}).setdefault(name, str(part.source.path))
    for found in spellings.values():
        if len(found) > 1:
            (a, where_a), (b, where_b) = list(found.items())[:2]
            if where_a != where_b:
                where = f"{a!r} ({where_a}) and {b!r} ({where_b})"
            else:
                where = f"{a!r} and {b!r} (both in {where_a})"
            raise PlissInputError(f"labels: {where} differ only in case, and would train two "
                                  "categories; give one spelling")


def _check_rooms_agree(parts) -> None:
    """``--by room`` over several Sequences: a room id must name one room in all of them
    (the ids are each recording's own; two homes' ``room-1`` are two rooms)."""
    seen: dict[int, tuple[str, str]] = {}
    first_plan = None
    for part in parts:
        sequence = part.source.sequence
        where = str(sequence.path)
        if sequence.has("rooms.geojson"):
            plan = {r["id"]: (r["category"], np.asarray(r["polygon"], float))
                    for r in sequence.rooms}
            if first_plan is None:
                first_plan = (where, plan)
            elif not _same_plan(first_plan[1], plan):
                raise PlissInputError(
                    f"--by room: {first_plan[0]} and {where} are of different homes (their "
                    "rooms.geojson differ); room ids name the rooms of one home")
        categories, room_ids = sequence.categories, sequence.room_ids
        for room in np.unique(room_ids[room_ids >= 0]).tolist():
            kinds = set(categories[room_ids == room].tolist()) - {TRANSITION}
            for kind in kinds:
                first = seen.setdefault(room, (kind, where))
                if first[0] != kind:
                    raise PlissInputError(
                        f"--by room: room {room} is {first[0]!r} in {first[1]} and {kind!r} in "
                        f"{where}; room ids name the rooms of one home (train rooms on "
                        "recordings of the same home)")


def _same_plan(a: dict, b: dict) -> bool:
    """Whether two ``{room id: (category, polygon)}`` plans are one (to a micrometre)."""
    return a.keys() == b.keys() and all(
        a[k][0] == b[k][0] and a[k][1].shape == b[k][1].shape
        and np.allclose(a[k][1], b[k][1], rtol=0.0, atol=1e-6) for k in a)


def train_model(
    paths: list[str | os.PathLike],
    *,
    kind: str = "centrist3",
    every: int = 3,
    levels: int = 1,
    n_words: int = DEFAULT_WORDS,
    max_side: int | None = DEFAULT_MAX_SIDE,
    label_by: str = "category",
    codebook_images: int = 500,
    replicates: int = 300,
    significance: float = 0.01,
    untrained: tuple[str, ...] = (),
    shared_views: bool = False,
    heldout_null: bool = False,
    keep_views: bool = False,
    rng: SeedLike = None,
    progress: bool = True,
) -> ModelBundle:
    """Codebook, prior ``alpha0``, place models and novelty thresholds from labeled images.

    Parameters
    ----------
    paths : list of path-like
        Sequences with ``labels.csv`` or folders of category folders.
    kind : str
        Feature kind (:data:`pliss.features.KINDS`).
    every : int
        Train the place models on every ``every``-th frame (the paper: 3).
    levels : int
        Finest pyramid level (1: two levels, as the paper).
    n_words : int
        Codebook size for kinds that learn one (the paper: 256).
    max_side : int or None
        Image resizing (see :class:`pliss.features.FeatureExtractor`).
    label_by : {"category", "room"}
        Categories (categorization) or rooms (place recognition, labels ``room-<id>``).
    codebook_images : int
        Images the codebook's descriptors are sampled from (the paper: 500).
    replicates, significance
        Bootstrap draws and level of the novelty thresholds
        (:func:`pliss.places.novelty.calibrate_places`).
    untrained : tuple of str
        Labels whose frames train no place model (they still feed the codebook and the
        prior); at run time such places are found as new ones, and ``pliss eval`` scores
        them as ``transition``.
    shared_views, heldout_null : bool
        The null the stored novelty thresholds are calibrated for: segments whose frames
        share a view, and the level of held-out training visits (one source at a time where
        a label has several, one visit otherwise); runs asking for the same null use them
        (:class:`pliss.places.PlaceLabeler`).
    keep_views : bool
        Keep the training frames as the places' views (:mod:`pliss.places.mixture`).
    rng : int or numpy.random.Generator
        One seed for the codebook, the prior's sample and the calibration.
    progress : bool
        Show progress bars.

    Returns
    -------
    ModelBundle
    """
    if not paths:
        raise PlissInputError("SEQUENCE: expected at least one training source")
    # A source twice: its frames would count twice (and hold themselves out with --heldout-null).
    check_distinct(paths, "SEQUENCE")
    rng = as_generator(rng)
    spec = get_kind(kind)
    parts = [part for p in paths for part in labeled_images(p, every=every, label_by=label_by)]
    reserved = sorted({str(n) for part in parts for n in part.labels
                       if str(n).startswith(NEW_PLACE_PREFIX)})
    if reserved:  # a run names the places it finds so
        raise PlissInputError(f"labels: {reserved} name the places a run finds (new-N); rename "
                              f"the category")
    _check_spellings(parts)
    kept = sum(len(part.indices) for part in parts)
    if kept < 2:  # the prior is fitted to two or more
        raise PlissInputError(f"training needs 2 labeled frames or more, got {kept}"
                              + (f" (--every {every} keeps one frame in {every}; a smaller "
                                 "one keeps more)" if every > 1 else ""))
    if label_by == "room" and len(parts) > 1:
        _check_rooms_agree(parts)
    codebook = None
    if spec.needs_codebook:
        folders = [part.source.path for part in parts]
        codebook = learn_codebook_from_images(folders, spec.name, n_words=n_words,
                                              n_images=codebook_images, max_side=max_side,
                                              rng=rng, progress=progress)
    extractor = FeatureExtractor(spec.name, codebook=codebook, levels=levels, max_side=max_side)
    total = sum(len(part.indices) for part in parts)
    histograms = np.empty((total, extractor.dimension), np.int64)
    row = 0
    with tqdm(total=total, desc=f"{spec.name} training features", unit="frame",
              disable=not progress, leave=False) as bar:
        for part in parts:
            for index in part.indices:
                histograms[row] = extractor.histogram(
                    part.source.read(int(index)), source=str(part.source.files[int(index)]))
                row += 1
                bar.update()
    labels = np.concatenate([part.labels for part in parts]).astype(str)
    absent = sorted(set(untrained) - set(labels))
    if absent:
        raise PlissInputError(f"--untrained: {absent} label no training frame; the labels are "
                              f"{sorted(str(name) for name in set(labels))}")
    labels = np.where(np.isin(labels, list(untrained)), TRANSITION, labels)
    sources = np.repeat(np.arange(len(parts)), [len(part.indices) for part in parts])
    places = fit_place_models(histograms, labels, groups=sources, keep_views=keep_views, rng=rng)
    with tqdm(total=places.n_labels + 1, desc="novelty thresholds", unit="place",
              disable=not progress, leave=False) as bar:
        places = calibrate_places(places, significance=significance, replicates=replicates,
                                  shared_views=shared_views,
                                  heldout=(histograms, labels, sources) if heldout_null else None,
                                  rng=rng, progress=bar.update)
    meta = {
        # Resolved: pliss eval tells a training Sequence from any working folder.
        "sources": [str(Path(p).resolve()) for p in paths], "every": int(every),
        "label_by": label_by,
        "frames": int(total), "n_words": extractor.n_words, "untrained": sorted(untrained),
        "frames_per_label": {name: int((labels == name).sum()) for name in places.names},
        "shared_views": bool(shared_views), "heldout_null": bool(heldout_null),
        "views": bool(keep_views),
    }
    return ModelBundle(kind=spec.name, levels=extractor.levels, max_side=max_side,
                       codebook=codebook, places=places, meta=meta)
