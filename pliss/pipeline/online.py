"""PLISS online over a Sequence, writing a RUN folder (:mod:`pliss.io.run`) as it goes.

Every frame is read, turned into a histogram and given to a
:class:`pliss.places.PlaceLabeler`; its :class:`~pliss.places.FrameResult` is appended to
``frames.jsonl`` and flushed before the next frame is read, so an interrupted run keeps every
frame it finished (``run.json`` says ``complete: false``). One process writes a RUN at a
time: the run holds the RUN's lock (:mod:`pliss.io.lock`) from its first check of an earlier
RUN to its last write.

When the run completes, ``posterior.npz`` gets ``triplets`` (K, 3) float: ``(t,
run_length, probability)`` of every run length at least 1e-3 probable at each frame (the
heat map of the report's strip figure) and ``changepoints`` (M,) int, the filter's MAP
segmentation of the whole run (first frames of its segments after frame 0), from which
:func:`read_run_by_segments` reads the finished run with every frame labeled from its whole
segment.

Resuming (``resume=True``) relies on one seed reproducing a run: the recorded frames are
written back at once, then replayed through a fresh labeler (features recomputed, nothing
written) and each replayed result is checked against its record, so a RUN made with other
settings, another model or another Sequence is refused naming the file and the first frame
that differs. The run then continues where it stopped.

Overwriting (``overwrite=True``) an earlier RUN writes the new one beside it and puts it in
place when it completes: a run that fails or is interrupted leaves the earlier one as it was.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pliss.errors import PlissInputError
from pliss.features import FeatureExtractor, ImageSource
from pliss.io.atomic import atomic_directory, check_replaceable
from pliss.io.lock import exclusive_writer
from pliss.io.npz import load_npz, save_npz
from pliss.io.run import POSTERIOR_FILE, Run, RunWriter, read_run, read_run_meta
from pliss.io.text import JSON_ERRORS, read_text
from pliss.pipeline.bundle import ModelBundle
from pliss.places import PlaceLabeler, learn_prior, stream_view_ratio
from pliss.places.labeler import DEFAULT_CALIBRATION_REPLICATES
from pliss.places.learning import FOUND_PLACE_PRIOR_FRAMES
from pliss.places.prior import view_tiles
from pliss.places.segment_test import segment_strengths
from pliss.places.segments import segment_rows
from pliss.validation import SeedLike, as_generator, check_array, same_path

PRIOR_SAMPLE = 500  # frames the unsupervised prior is fitted to (the paper's 500 images)
POSTERIOR_THRESHOLD = 1e-3  # run lengths at least this probable go to posterior.npz


def read_posterior(run: str | os.PathLike, field: str = "triplets") -> np.ndarray | None:
    """``posterior.npz``'s ``triplets`` ``(K, 3)`` (t, run_length, probability) or
    ``changepoints`` ``(M,)``; None if the file is absent."""
    path = Path(run) / POSTERIOR_FILE
    if not path.is_file():
        return None
    values = load_npz(path, (field,), content="the posterior")[field]
    if field == "triplets":
        if values.dtype.kind not in "iuf" or values.ndim != 2 or values.shape[1:] != (3,):
            raise PlissInputError(f"field 'triplets': expected (K, 3) numbers, got "
                                  f"{values.dtype} {values.shape}", source=str(path))
        return check_array(values, "field 'triplets'", source=str(path))
    if values.dtype.kind not in "iu" or values.ndim != 1:  # a float or bool was cast silently
        raise PlissInputError(f"field {field!r}: expected (M,) whole frame numbers, got "
                              f"{values.dtype} {values.shape}", source=str(path))
    if len(values) and (values[0] <= 0 or (np.diff(values) <= 0).any()):
        raise PlissInputError(f"field {field!r}: expected strictly increasing frames > 0, got "
                              f"{values.tolist()[:10]}", source=str(path))
    return values.astype(np.int64)


def run_by_segments(recorded: Run, changepoints, *, source: str | None = None) -> Run:
    """``recorded`` read by its MAP segmentation ``changepoints`` (:mod:`pliss.places.segments`).

    Every frame's ``labels``, ``probabilities`` and ``p_label`` are those recorded at the
    frame its segment of the MAP segmentation (``posterior.npz``) is read from; the online
    change-point probability, run length and new-place and forgotten events are kept as
    recorded. A frame recorded after a discovered label was forgotten may so carry it again,
    when its segment is read from a frame before.

    Raises
    ------
    PlissInputError
        If the segmentation does not fit the recorded frames (named by ``source``).
    """
    try:
        rows = segment_rows(recorded.map_run_length, changepoints)
    except PlissInputError as exc:
        raise PlissInputError(str(exc), source=source) from None
    return dataclasses.replace(recorded, labels=recorded.labels[rows],
                               probabilities=recorded.probabilities[rows],
                               p_label=recorded.p_label[rows])


def read_run_by_segments(run: str | os.PathLike) -> Run:
    """A finished RUN folder read by segments (:func:`run_by_segments`).

    Raises
    ------
    PlissInputError
        If the run has no ``posterior.npz`` (it is written when the run completes) or its
        segmentation does not fit the recorded frames.
    """
    changepoints = read_posterior(run, "changepoints")
    if changepoints is None:
        raise PlissInputError("no MAP segmentation to read the run by: posterior.npz is "
                              "written when a run completes", source=str(Path(run)))
    return run_by_segments(read_run(run), changepoints, source=str(Path(run)))


def _records(path: Path) -> list[dict]:
    """Whole lines of an existing ``frames.jsonl`` (a torn last line is dropped)."""
    frames_path = path / "frames.jsonl"
    if not frames_path.is_file():
        return []
    records = []
    lines = read_text(frames_path).splitlines()
    for number, line in enumerate(lines, start=1):
        try:
            records.append(json.loads(line))
        except JSON_ERRORS:
            if number != len(lines):
                raise PlissInputError(f"line {number}: not valid JSON",
                                      source=str(frames_path)) from None
    return records


SETTINGS_BEFORE_RECORDED = {"shared_views": False, "heldout_null": False,
                            "model_choice": False, "likelihood_power": 1.0,
                            "learn_revisits": False, "new_place_prior_strength": 1.0,
                            "prior_strength": 50.0}
"""Settings a RUN's ``run.json`` may lack (recorded later), with the value such runs used."""


def _existing_run(path: Path, settings: dict, *, resume: bool, overwrite: bool,
                  digest: str) -> tuple[list[dict], dict]:
    """The records of the run to resume and its ``run.json`` (none and ``{}`` otherwise)."""
    if resume and overwrite:
        raise PlissInputError("--resume and --overwrite: give one (continue the run, or "
                              "replace it)", source=str(path))
    meta_path = path / "run.json"
    if not meta_path.exists():
        if resume:
            raise PlissInputError("--resume: there is no run to resume", source=str(meta_path))
        check_replaceable(path, "run.json")  # never write a RUN into a Sequence or the like
        return [], {}
    meta = read_run_meta(meta_path)
    if not resume:
        if overwrite:
            return [], {}
        if meta.get("complete"):
            raise PlissInputError("a complete run is already there; pass --overwrite to run "
                                  "again", source=str(path))
        raise PlissInputError("an interrupted run is already there; pass --resume to continue "
                              "it or --overwrite to start again", source=str(path))
    if meta.get("complete"):
        raise PlissInputError("--resume: the run is complete already", source=str(meta_path))
    if meta.get("sequence_digest") not in (None, digest):  # refused before anything is written
        raise PlissInputError(
            f"--resume: the run was made from another Sequence ({meta.get('sequence')}, digest "
            f"{meta['sequence_digest']}; this one's is {digest})", source=str(meta_path))
    # Runs recorded before a setting existed ran with its default (the test with the filter's
    # own estimate).
    recorded = {**SETTINGS_BEFORE_RECORDED, **(meta.get("settings") or {})}
    recorded.setdefault("test_prior_strength", recorded.get("prior_strength"))
    if isinstance(recorded.get("model"), str) and isinstance(settings.get("model"), str) \
            and same_path(recorded["model"], settings["model"]):
        recorded["model"] = settings["model"]  # runs before paths were resolved named it so
    if recorded != settings:
        differing = sorted(k for k in set(settings) | set(recorded)
                           if settings.get(k) != recorded.get(k))
        values = "; ".join(f"{k} recorded {recorded.get(k)!r}, now {settings.get(k)!r}"
                           for k in differing)
        raise PlissInputError(f"--resume: the run was made with other settings ({differing}): "
                              f"{values}", source=str(meta_path))
    return _records(path), meta


def _same(record: dict, replayed: dict) -> bool:
    if record.get("frame") != replayed["frame"] or record.get("label") != replayed["label"]:
        return False
    p, q = record.get("p_label"), replayed["p_label"]
    return p is None or math.isclose(float(p), float(q), rel_tol=1e-6, abs_tol=1e-9)


def make_labeler(bundle: ModelBundle | None, histograms_for_prior, windows=None, *,
                 unsupervised: bool,
                 particles: int | None, expected_length: float, significance: float,
                 replicates: int, keep_new_places: bool = True,
                 learn_revisits: bool | None = None,
                 prior_strength: float | None = None, shared_views: bool = False,
                 heldout_null: bool = False, model_choice: bool = False,
                 likelihood_power: float = 1.0, found_place_prior: float | None = None,
                 test_prior_strength: float | None = None, rng: SeedLike = None) -> PlaceLabeler:
    """The labeler of a run: trained places, or unsupervised from the bundle's or a new prior,
    its null at the view ratio of the stream's ``windows()`` (``(histograms, groups)``, see
    :func:`pliss.places.prior.stream_view_ratio`) when given."""
    places = None if unsupervised or bundle is None else bundle.places
    alpha0 = view_ratio = None
    if places is None:
        alpha0 = bundle.places.alpha0 if bundle is not None else learn_prior(histograms_for_prior())
        view_ratio = None if windows is None else stream_view_ratio(*windows())
    return PlaceLabeler(places=places, alpha0=alpha0, view_ratio=view_ratio,
                        expected_length=expected_length,
                        n_particles=particles, significance=significance,
                        calibration_replicates=replicates, keep_new_places=keep_new_places,
                        learn_revisits=learn_revisits,
                        prior_strength=prior_strength, shared_views=shared_views,
                        heldout_null=heldout_null, model_choice=model_choice,
                        likelihood_power=likelihood_power,
                        new_place_prior_strength=found_place_prior,
                        test_prior_strength=test_prior_strength, rng=rng)


def run_sequence(
    sequence: str | os.PathLike,
    out: str | os.PathLike,
    *,
    bundle: ModelBundle | None = None,
    model_path: str | None = None,
    unsupervised: bool = False,
    kind: str = "centrist3",
    levels: int = 1,
    particles: int | None = 100,
    expected_length: float = 250.0,
    significance: float = 0.01,
    replicates: int = DEFAULT_CALIBRATION_REPLICATES,
    keep_new_places: bool = True,
    learn_revisits: bool | None = None,
    prior_strength: float | None = None,
    shared_views: bool = False,
    heldout_null: bool = False,
    model_choice: bool = False,
    likelihood_power: float = 1.0,
    found_place_prior: float | None = None,
    test_prior_strength: float | None = None,
    seed: int = 0,
    resume: bool = False,
    overwrite: bool = False,
    progress: bool = True,
) -> Path:
    """Label a Sequence online and write the RUN folder ``out``.

    Parameters
    ----------
    sequence : path-like
        Sequence folder with ``frames/``.
    out : path-like
        RUN folder.
    bundle : ModelBundle, optional
        Trained model. Without it the run is unsupervised with ``kind``/``levels`` features
        and a prior fitted to up to 500 frames of the Sequence drawn at random.
    model_path : str, optional
        Recorded in the settings, resolved to an absolute path.
    unsupervised : bool
        Ignore the bundle's place models (its features and prior are still used).
    particles : int or None
        Run-length particles; None runs the exact filter.
    expected_length, significance
        Hazard ``lambda`` (frames) and the novelty test's level.
    replicates : int
        Bootstrap draws calibrating the novelty test of each place found during the run.
    keep_new_places : bool
        Keep discovered places for revisits (unsupervised runs need it); False forgets each
        when its segment ends (categorization: an unknown place is ``transition`` anyway).
    learn_revisits : bool, optional
        Discovered places learn from later segments labeled as them; by default when the run
        is unsupervised (:class:`pliss.places.PlaceLabeler`).
    prior_strength : float, optional
        Frames' worth of ``alpha0`` regularising each segment's online DCM parameter; by
        default 50 with trained places, 100 unsupervised (:class:`pliss.places.PlaceLabeler`).
    shared_views : bool
        Calibrate the novelty test for segments whose frames share a view
        (:class:`pliss.places.PlaceLabeler`).
    heldout_null : bool
        The novelty test at the level of held-out training visits (a model trained with it;
        :class:`pliss.places.PlaceLabeler`).
    model_choice : bool
        Segments predicted by the places' models as well as their own
        (:class:`pliss.places.PlaceLabeler`).
    likelihood_power : float
        With ``model_choice``, the power in (0, 1] on the frames' likelihoods in the mixture
        (:class:`pliss.places.PlaceLabeler`).
    found_place_prior : float, optional
        Frames' worth of ``alpha0`` a place the run finds is fitted with (the labeler's
        ``new_place_prior_strength``; by default 10 unsupervised, 1 beside trained places).
    test_prior_strength : float, optional
        Frames' worth of ``alpha0`` in the segment estimate the novelty test scores; by
        default ``prior_strength`` with trained places, 20 unsupervised
        (:mod:`pliss.places.segment_test`). Both are recorded as used.
    seed : int
        Seed of the labeler (and the prior's sample).
    resume, overwrite : bool
        Continue an interrupted run / replace an existing one (see the module docstring).
    progress : bool
        Show a progress bar.

    Returns
    -------
    Path
        ``out``.
    """
    out = Path(out)
    if not Path(sequence).exists():  # a run reads Sequences only (not image folders)
        raise PlissInputError("expected a Sequence folder (with sequence.json); nothing is "
                              "there", source=str(sequence))
    source = ImageSource(sequence)
    if source.sequence is None:
        raise PlissInputError("expected a Sequence folder (with sequence.json)",
                              source=str(sequence))
    extractor = (bundle.extractor() if bundle is not None
                 else FeatureExtractor(kind, levels=levels))
    unsupervised = bool(unsupervised or bundle is None)
    learn_revisits = unsupervised if learn_revisits is None else bool(learn_revisits)
    prior_strength, test_prior_strength = segment_strengths(unsupervised, prior_strength,
                                                            test_prior_strength)
    settings = {
        # Resolved, so that pliss eval finds the model (and its training frames) from any
        # working folder.
        "model": str(Path(model_path).resolve()) if model_path is not None else None,
        "unsupervised": unsupervised,
        "kind": extractor.kind, "levels": extractor.levels, "particles": particles,
        "expected_length": float(expected_length), "significance": float(significance),
        "replicates": int(replicates), "keep_new_places": bool(keep_new_places),
        "learn_revisits": learn_revisits,
        "new_place_prior_strength": float(found_place_prior) if found_place_prior is not None
        else FOUND_PLACE_PRIOR_FRAMES if unsupervised else 1.0,
        "prior_strength": float(prior_strength), "shared_views": bool(shared_views),
        "heldout_null": bool(heldout_null), "model_choice": bool(model_choice),
        "likelihood_power": float(likelihood_power), "seed": int(seed),
        "test_prior_strength": test_prior_strength,
        "n_frames": len(source),
    }
    with exclusive_writer(out):  # one process writes a RUN at a time
        done, recorded = _existing_run(out, settings, resume=resume, overwrite=overwrite,
                                       digest=source.sequence.digest)
        rng = as_generator(seed)
        cache: dict[int, np.ndarray] = {}

        def histogram(index: int) -> np.ndarray:
            if index not in cache:
                cache[index] = extractor.histogram(source.read(index),
                                                   source=str(source.files[index]))
            return cache[index]

        def prior_histograms() -> np.ndarray:
            sample = np.sort(rng.choice(len(source), min(PRIOR_SAMPLE, len(source)), replace=False))
            return np.stack([histogram(int(i)) for i in sample])

        def view_windows() -> tuple[np.ndarray, np.ndarray]:
            # As many frames as the prior's sample, in tiles of consecutive frames.
            rows, groups = view_tiles(len(source), PRIOR_SAMPLE, rng)
            return np.stack([histogram(int(i)) for i in rows]), groups

        labeler = make_labeler(bundle, prior_histograms, view_windows, unsupervised=unsupervised,
                               particles=particles, expected_length=expected_length,
                               significance=significance, replicates=replicates,
                               keep_new_places=keep_new_places, learn_revisits=learn_revisits,
                               prior_strength=prior_strength, shared_views=shared_views,
                               heldout_null=heldout_null, model_choice=model_choice,
                               likelihood_power=likelihood_power,
                               found_place_prior=found_place_prior,
                               test_prior_strength=test_prior_strength, rng=rng)
        labeler.filter.record_threshold = POSTERIOR_THRESHOLD
        if len(source):  # a Sequence whose first frame cannot be read leaves no RUN behind
            histogram(0)
        times = source.sequence.times if source.sequence.has("poses.csv") else None
        # --overwrite: the earlier run stays until this one completes (a failure keeps it).
        replacing = overwrite and (out / "run.json").exists()
        with (atomic_directory(out, marker="run.json") if replacing
              else contextlib.nullcontext(out)) as target:
            identity = (str(Path(sequence).resolve()), source.sequence.digest)
            # A resume keeps the recorded Sequence until its replay agrees (a refused one leaves
            # run.json naming what it named).
            writer = RunWriter(target, label_names=list(labeler.label_names),
                               sequence=recorded.get("sequence") if done else identity[0],
                               sequence_digest=recorded.get("sequence_digest") if done
                               else identity[1], settings=settings, kept=done)
            with writer, tqdm(total=len(source), desc="PLISS", unit="frame", disable=not progress,
                              leave=False) as bar:
                _label_frames(labeler, histogram, cache, writer, done, times, bar,
                              n_frames=len(source), frames_path=out / "frames.jsonl",
                              identity=identity)
                save_npz(target / POSTERIOR_FILE, triplets=labeler.filter.posterior_triplets(),
                         changepoints=np.asarray(labeler.changepoints(), dtype=np.int64))
    return out


def _label_frames(labeler, histogram, cache: dict, writer: RunWriter, done: list[dict], times,
                  bar, *, n_frames: int, frames_path: Path, identity: tuple[str, str]) -> None:
    """Label every frame, writing each record; the first ``len(done)``, which ``writer`` kept,
    are replayed, each replay checked against its record (a resume), and once they agree the
    RUN names the Sequence ``identity`` (its path and digest)."""
    for index in range(n_frames):
        result = labeler.update(histogram(index))
        cache.pop(index, None)
        record = result.to_record(None if times is None else float(times[index]))
        for name in result.label_names:
            if name not in writer.label_names:
                writer.add_label(name)
        if index < len(done):
            if not _same(done[index], record):
                was = {k: done[index].get(k) for k in ("label", "p_label")}
                raise PlissInputError(
                    f"--resume: frame {index} replays as {record['label']!r} (p_label "
                    f"{record['p_label']:.6g}) but was recorded as {was['label']!r} "
                    f"(p_label {was['p_label']}); the run was not made from this Sequence "
                    "and model", source=str(frames_path))
            if index == len(done) - 1:
                writer.identify(*identity)
        else:
            writer.write(record)
        bar.update()
