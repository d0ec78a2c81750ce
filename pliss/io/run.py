"""The RUN folder: per-frame results of ``pliss run``.

``run.json`` holds what the run is (label names, settings, whether it finished) and is
written atomically at the start and again at the end; ``frames.jsonl`` gets one JSON line per
frame, appended and flushed as the run goes, so an interrupted run keeps what it did (flushed
to the disk, ``fsync``, when a resume has written back the recorded frames and at the end). A
RUN can be read while it is written (:func:`read_run`). The format is described in
``docs/dataset-format.md``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import (
    check_replaceable,
    make_parent,
    naming_write_errors,
    open_temporary,
    remove_leftovers,
    sync_folder,
    write_text,
)
from pliss.io.text import JSON_ERRORS, brief, read_text
from pliss.records import same_fields
from pliss.validation import check_format_version, check_label_names

FORMAT_NAME = "pliss-run"
FORMAT_VERSION = 1
FRAME_FIELDS = ("frame", "label", "distribution")
POSTERIOR_FILE = "posterior.npz"  # written by `pliss run` when the run completes
SUM_TOLERANCE = 1e-6


class RunWriter:
    """Write a RUN folder frame by frame.

    Parameters
    ----------
    path : path-like
        The RUN folder: created, empty, or an earlier RUN (its ``frames.jsonl`` is replaced);
        a folder holding other files is refused.
    label_names : sequence of str
        Labels known at the start.
    sequence : str, optional
        The Sequence the run read.
    sequence_digest : str, optional
        Its :attr:`pliss.io.Sequence.digest`, checked when the RUN is read with a Sequence.
    settings : dict, optional
        JSON-serialisable settings, recorded as given.
    kept : sequence of dict, optional
        Records of an interrupted run to keep (a resume): written first, as by
        :meth:`write`, into a new ``frames.jsonl`` that replaces the old one only once they
        are all in, so a resume interrupted at any point keeps every recorded frame.

    Examples
    --------
    >>> import tempfile, os, shutil
    >>> path = os.path.join(tempfile.mkdtemp(), "run")
    >>> with RunWriter(path, label_names=["kitchen", "office"]) as run:
    ...     run.write({"frame": 0, "label": "kitchen", "distribution": {"kitchen": 0.75,
    ...                "office": 0.25}})
    >>> read_run(path).probabilities.tolist()
    [[0.75, 0.25]]
    >>> shutil.rmtree(os.path.dirname(path))
    """

    def __init__(self, path: str | os.PathLike, *, label_names, sequence=None,
                 sequence_digest=None, settings=None, kept=()):
        self.path = Path(path)
        self.label_names: list[str] = list(check_label_names(
            [str(n) for n in label_names], "label_names"))  # as read_run will read them
        if len(set(self.label_names)) != len(self.label_names):
            raise PlissInputError(f"label_names: expected unique names, got {self.label_names}")
        self.sequence = None if sequence is None else str(sequence)
        self.sequence_digest = sequence_digest
        self.settings = dict(settings or {})
        self._kept = list(kept)
        for record in self._kept:  # the labels the kept frames name, in order of appearance
            for name in record.get("distribution", {}):
                if str(name) not in self.label_names:
                    self.label_names.append(str(name))
        self._handle = None

    def _write_meta(self, complete: bool) -> None:
        meta = {
            "format": FORMAT_NAME, "version": FORMAT_VERSION, "sequence": self.sequence,
            "sequence_digest": self.sequence_digest,
            "label_names": self.label_names, "complete": complete, "settings": self.settings,
        }
        write_text(self.path / "run.json", json.dumps(meta, indent=2))

    def __enter__(self) -> RunWriter:
        make_parent(self.path)
        check_replaceable(self.path, "run.json")  # a folder of other data is not a RUN's
        self.path.mkdir(exist_ok=True)
        remove_leftovers(self.path)
        self._write_meta(False)
        # A posterior an earlier run left in this folder would otherwise sit beside the new
        # frames if this one is interrupted; `pliss run` writes it again when this completes.
        (self.path / POSTERIOR_FILE).unlink(missing_ok=True)
        frames = self.path / "frames.jsonl"
        self._handle, tmp = open_temporary(frames)
        mode = frames.stat().st_mode if frames.exists() else None  # a resume's file keeps it
        self._written = 0
        try:
            for record in self._kept:
                self.write(record)
            # The kept frames reach the disk before their file replaces the old one (closed
            # first: Windows renames no open file); later frames are appended to it.
            os.fsync(self._handle.fileno())
            self._handle.close()
            os.replace(tmp, frames)
            sync_folder(self.path)
            self._handle = open(frames, "a", encoding="utf-8")  # closed on exit
            if mode is not None:  # set once it is open: a read-only file is still appended
                os.chmod(frames, mode)
        except BaseException:
            self._handle.close()
            tmp.unlink(missing_ok=True)
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            with naming_write_errors(self.path / "frames.jsonl"):
                try:  # a line a full disk refused is still buffered
                    self._handle.flush()
                    os.fsync(self._handle.fileno())  # all frames on disk before "complete"
                finally:
                    self._handle.close()
        finally:
            self._write_meta(exc_type is None)

    def identify(self, sequence: str | None, sequence_digest: str | None) -> None:
        """Name the Sequence the run reads (a resumed run, once its replay agrees)."""
        self.sequence = None if sequence is None else str(sequence)
        self.sequence_digest = sequence_digest
        self._write_meta(False)

    def add_label(self, name: str) -> None:
        """Register a label created during the run (e.g. ``"new-1"``)."""
        name = check_label_names([str(name)], "add_label")[0]
        if name in self.label_names:
            raise PlissInputError(f"add_label: label {name!r} exists already")
        self.label_names.append(name)
        self._write_meta(False)

    def write(self, result: dict) -> None:
        """Append one frame's result (the keys of the RUN format) and flush it; frames come
        one per line, 0, 1, 2, ... in order, as :func:`read_run` reads them."""
        missing = [k for k in FRAME_FIELDS if k not in result]
        if missing:
            raise PlissInputError(f"frame result: missing field(s) {missing}")
        _check_frame(result["frame"], self._written, "frame result", "one")
        unknown = [k for k in dict.fromkeys([result["label"], *result["distribution"]])
                   if k not in self.label_names]
        if unknown:
            raise PlissInputError(
                f"frame {result['frame']}: label or distribution names unknown label(s) "
                f"{unknown}; register them with add_label first")
        if self._handle is None:
            raise RuntimeError("RunWriter.write: use the writer as a context manager")
        values = [float(p) for p in result["distribution"].values()]
        total = math.fsum(values)
        if abs(total - 1.0) > SUM_TOLERANCE or min(values, default=-1.0) < 0:
            raise PlissInputError(
                f"frame {result['frame']}: distribution sums to {total:.9g}, expected "
                f"non-negative values summing to 1 (tolerance {SUM_TOLERANCE})"
            )
        record = {key: _plain(value) for key, value in result.items()}
        with naming_write_errors(self.path / "frames.jsonl"):
            self._handle.write(json.dumps(record) + "\n")
            self._handle.flush()
        self._written += 1


def _plain(value):
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    return value


@dataclass(frozen=True, eq=False, repr=False)
class Run:
    """A RUN read back.

    Attributes
    ----------
    label_names : tuple of str
        Every label of the run, in order of creation.
    frames : (T,) int
        Sequence frame of each row.
    labels : (T,) str
        MAP label per frame.
    probabilities : (T, L) float
        Label distribution per frame over ``label_names`` (0 for labels not yet known).
    p_label, cp_probability : (T,) float
        Probability of the MAP label; change-point probability (NaN where absent).
    map_run_length : (T,) int
        MAP run length (-1 where absent).
    new_place : (T,) bool
        Whether the frame opened a new place.
    forgotten : dict of str to int
        Discovered labels the run dropped again (false alarms of the novelty test), each with
        the frame it was dropped at; their columns of ``probabilities`` are 0 from then on.
    complete : bool
        Whether the run finished.
    torn_lines : int
        Torn last lines ignored (0 or 1).
    sequence, sequence_digest : str or None
        The Sequence the run read and its :attr:`pliss.io.Sequence.digest` (None in RUNs
        written before it was recorded, or by other writers).
    digest : str or None
        16 hex digits of SHA-256 over the lines of ``frames.jsonl`` read (a torn last line
        aside): what a map made from the run records, so that it is scored with that run.
    path : str or None
        The RUN folder read (None for a RUN made in memory).
    """

    label_names: tuple[str, ...]
    frames: np.ndarray
    labels: np.ndarray
    probabilities: np.ndarray
    p_label: np.ndarray
    cp_probability: np.ndarray
    map_run_length: np.ndarray
    new_place: np.ndarray
    forgotten: dict[str, int]
    complete: bool
    torn_lines: int
    sequence: str | None = None
    sequence_digest: str | None = None
    digest: str | None = None
    path: str | None = None

    __eq__ = same_fields  # arrays by value (pliss.records)

    def __repr__(self) -> str:
        return (f"Run({self.path!r}, frames={len(self.frames)}, labels={self.label_names}, "
                f"complete={self.complete})")

    def check_sequence(self, sequence) -> None:
        """Refuse to be read with a :class:`pliss.io.Sequence` the run was not made from:
        another digest (when the run recorded one), or other frames (:meth:`check_length`)."""
        if self.sequence_digest is not None and self.sequence_digest != sequence.digest:
            raise PlissInputError(
                f"the run was made from another Sequence ({self.sequence}, digest "
                f"{self.sequence_digest}; this one's sequence.json gives "
                f"{sequence.digest})", source=str(sequence.path))
        self.check_length(sequence.n_frames, str(sequence.path))

    def check_length(self, n_frames: int, source: str) -> None:
        """Refuse a run without frames, and a complete run whose frames are not the
        ``n_frames`` of the Sequence ``source`` it is read with (a run of another Sequence);
        an interrupted run may hold fewer."""
        if len(self.frames) == 0:
            raise PlissInputError("the run holds no frames (it stopped, or is starting, before "
                                  "its first)",
                                  source=self.path or source)
        if self.complete and len(self.frames) != n_frames:
            raise PlissInputError(
                f"the run is complete with {len(self.frames)} frames, the Sequence has "
                f"{n_frames}: the run was not made from this Sequence", source=source)


def _check_frame(frame, expected: int, where: str, unit: str) -> None:
    """A RUN holds one line per frame, 0, 1, 2, ... in order: written so, read so."""
    if isinstance(frame, bool) or not isinstance(frame, (int, np.integer)) or frame != expected:
        raise PlissInputError(f"{where}: frame {frame!r}, expected {expected} ({unit} per "
                              f"frame, in order from 0)")


def _number(value, default):
    return default if value is None else value


def read_run_settings(path: str | os.PathLike) -> dict:
    """The settings a RUN's ``run.json`` records (``pliss run``'s options; empty when it
    records none). For a RUN :func:`read_run` has read: the format is checked there."""
    meta = json.loads(read_text(Path(path) / "run.json"))
    settings = meta.get("settings") if isinstance(meta, dict) else None
    return settings if isinstance(settings, dict) else {}


def read_run_meta(meta_path: str | os.PathLike) -> dict:
    """A RUN's ``run.json`` (its path), its fields checked to be a RUN's of this version."""
    meta_path = Path(meta_path)
    if not meta_path.is_file():
        raise PlissInputError("not a RUN folder: run.json is missing", source=str(meta_path))
    try:
        meta = json.loads(read_text(meta_path))
    except JSON_ERRORS as exc:
        raise PlissInputError(f"not a RUN folder ({exc})", source=str(meta_path)) from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        got = meta.get("format") if isinstance(meta, dict) else meta
        raise PlissInputError(f"field 'format': expected {FORMAT_NAME!r}, got {brief(got)}",
                              source=str(meta_path))
    check_format_version(meta.get("version"), FORMAT_VERSION, source=str(meta_path))
    return meta


def _label_names(meta: dict, meta_path: Path) -> tuple[str, ...]:
    """``run.json``'s ``label_names``, checked as names."""
    return check_label_names((str(n) for n in meta.get("label_names", [])),
                             "field 'label_names'", source=str(meta_path))


def _labels_named(records: list) -> set[str]:
    """The labels the records name (as labels or in their distributions); what is not a
    name is left to the checks of each line."""
    named = set()
    for record in records:
        if isinstance(record, dict):
            if isinstance(record.get("label"), str):
                named.add(record["label"])
            if isinstance(record.get("distribution"), dict):
                named.update(record["distribution"])  # JSON object keys are strings
    return named


def read_run(path: str | os.PathLike) -> Run:
    """Read a RUN folder; a torn last line (an interrupted run) is ignored with a warning.

    Raises
    ------
    PlissInputError
        If ``run.json`` is missing or not of this format, a line other than the last is not
        valid JSON, a field is missing, a line's frame is not its number (from 0), or a
        distribution does not sum to 1 (1e-6).
    """
    path = Path(path)
    meta_path = path / "run.json"
    meta = read_run_meta(meta_path)
    names = _label_names(meta, meta_path)
    frames_path = path / "frames.jsonl"
    # A run starting writes run.json, then its frames file: read between them, no frames yet.
    starting = not meta.get("complete", False) and not frames_path.exists()
    lines = [] if starting else read_text(frames_path).split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    records, torn, kept = [], 0, hashlib.sha256()
    for number, line in enumerate(lines, start=1):
        try:
            records.append(json.loads(line))
        except JSON_ERRORS as exc:
            if number == len(lines) and not meta.get("complete", False):
                torn = 1
                warnings.warn(f"{frames_path}: ignoring torn last line {number}", stacklevel=2)
                continue
            raise PlissInputError(f"line {number}: not valid JSON ({exc})",
                                  source=str(frames_path)) from None
        kept.update(line.encode("utf-8") + b"\n")
    if not meta.get("complete", False) and not _labels_named(records) <= set(names):
        # A live run adds a label to run.json just before the frame that names it: read
        # between the two, the frame comes first. run.json read again names it (labels are
        # only ever added); it is the earlier read that says whether the run is complete.
        later = _label_names(read_run_meta(meta_path), meta_path)
        if later[:len(names)] == names:
            names = later
    index = {name: k for k, name in enumerate(names)}
    probabilities = np.zeros((len(records), len(names)))
    for row, record in enumerate(records):
        missing = [k for k in FRAME_FIELDS if k not in record]
        if missing:
            raise PlissInputError(f"line {row + 1}: missing field(s) {missing}",
                                  source=str(frames_path))
        _check_frame(record["frame"], row, f"{frames_path}: line {row + 1}", "one line")
        if not isinstance(record["label"], str) or record["label"] not in index:
            raise PlissInputError(f"line {row + 1}: label {record['label']!r} is not in "
                                  f"run.json label_names {list(names)}", source=str(frames_path))
        forgotten = record.get("forgotten")
        if forgotten is not None and (not isinstance(forgotten, list)
                                      or not all(isinstance(n, str) for n in forgotten)):
            raise PlissInputError(f"line {row + 1}: field 'forgotten': expected a list of "
                                  f"label names or null, got {forgotten!r}",
                                  source=str(frames_path))
        if not isinstance(record["distribution"], dict):
            raise PlissInputError(f"line {row + 1}: field 'distribution': expected an object "
                                  f"label -> probability, got {record['distribution']!r}",
                                  source=str(frames_path))
        for name, p in record["distribution"].items():
            if name not in index:
                raise PlissInputError(
                    f"line {row + 1}: label {name!r} is not in run.json label_names {list(names)}",
                    source=str(frames_path),
                )
            probabilities[row, index[name]] = float(p)
        total = probabilities[row].sum()
        negative = (probabilities[row] < 0).any()
        if not math.isfinite(total) or abs(total - 1.0) > SUM_TOLERANCE or negative:
            raise PlissInputError(
                f"line {row + 1} (frame {record['frame']}): distribution sums to "
                f"{float(total):.9g}, "
                f"expected non-negative values summing to 1 (tolerance {SUM_TOLERANCE})",
                source=str(frames_path),
            )

    def column(key, default, dtype):
        kind = bool if dtype is bool else (int, float)
        for row, record in enumerate(records):
            value = record.get(key)
            if value is not None and (not isinstance(value, kind)
                                      or (dtype is not bool and isinstance(value, bool))):
                raise PlissInputError(f"line {row + 1}: field {key!r}: expected "
                                      f"{'true or false' if dtype is bool else 'a number'} "
                                      f"or null, got {value!r}", source=str(frames_path))
        return np.array([_number(r.get(key), default) for r in records], dtype=dtype)

    digest = meta.get("sequence_digest")
    if digest is not None and not isinstance(digest, str):
        raise PlissInputError(f"field 'sequence_digest': expected a string or null, got "
                              f"{digest!r}", source=str(meta_path))
    return Run(
        label_names=names,
        frames=column("frame", -1, np.int64),
        labels=np.array([str(r["label"]) for r in records], dtype=object),
        probabilities=probabilities,
        p_label=column("p_label", math.nan, float),
        cp_probability=column("cp_probability", math.nan, float),
        map_run_length=column("map_run_length", -1, np.int64),
        new_place=column("new_place", False, bool),
        forgotten={name: int(r["frame"]) for r in records for name in r.get("forgotten") or ()},
        complete=bool(meta.get("complete", False)),
        sequence=None if meta.get("sequence") is None else str(meta["sequence"]),
        sequence_digest=digest,
        torn_lines=torn,
        digest=kept.hexdigest()[:16],
        path=str(path),
    )
