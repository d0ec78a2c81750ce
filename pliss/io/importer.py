"""Glue: any :class:`~pliss.io.recording.Recording` in, one Sequence folder out.

One streaming pass: each image is written as a PNG frame as soon as it is read (encoding runs
on a small thread pool, at most a few frames in flight) while the reader files poses and scans
(scans spooled to disk). Then every frame gets its pose and scan at once, vectorised, and is
kept, dropped or renumbered into time order. The Sequence appears only when complete; any
error leaves nothing at ``out``.

The frame clock is the image stream; a recording without images uses its laser scans as frames.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections import Counter, deque
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import make_parent, warn_leftovers
from pliss.io.label_csv import frame_labels, read_label_csv
from pliss.io.mapserver import read_map
from pliss.io.recording import PoseTrack, Recording, ScanSpool, Tracks
from pliss.io.sequence import CameraInfo, Mount, SequenceWriter
from pliss.io.sync import NearestMatcher, PoseInterpolator, median_rate
from pliss.validation import check_choice, check_positive

IN_FLIGHT = 8  # frames queued for encoding at most: bounds memory
# Frame PNG settings, fastest first. "fast" stores pixels unfiltered (about 0.9 MB per
# 640x480 frame); "compact" halves that with Huffman coding of row differences at about a
# quarter of the speed; "small" is zlib level 6 with adaptive filters, the slowest. OpenCV
# before 4.12 cannot choose the filter: there "fast" and "compact" take libpng's own.
_FILTER = hasattr(cv2, "IMWRITE_PNG_FILTER")
PNG_PRESETS = {
    "fast": (cv2.IMWRITE_PNG_COMPRESSION, 0,
             *((cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_NONE) if _FILTER else ())),
    "compact": (cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_STRATEGY,
                cv2.IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY,
                *((cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_UP) if _FILTER else ())),
    "small": (cv2.IMWRITE_PNG_COMPRESSION, 6),
}


@dataclass(frozen=True)
class ImportSummary:
    """What an import wrote and what it left out, by reason.

    Attributes
    ----------
    source, out : str
        The recording and the Sequence folder.
    frames, scans, poses : int
        Frames written, and how many of them got a scan and a pose.
    dropped : dict
        Frames left out, reason -> count (only with ``drop_unsynced``); a frame lacking both
        a pose and a scan counts under both reasons.
    kept_without : dict
        Frames kept although they lack a pose or scan, reason -> count.
    unsynced : int
        Frames lacking a pose or a scan or both (dropped or kept).
    skipped : dict
        Messages, lines or images that could not be used, reason -> count.
    reordered : int
        Frames that arrived out of timestamp order (the Sequence is sorted by time).
    time_span : (2,) float
        First and last frame timestamp in seconds (``nan`` without frames).
    notes : tuple of str
        Choices made on the way (topics picked, absent streams).
    """

    source: str
    out: str
    frames: int
    scans: int
    poses: int
    dropped: dict
    kept_without: dict
    skipped: dict
    reordered: int
    time_span: tuple[float, float]
    notes: tuple[str, ...] = ()
    unsynced: int = 0

    def format(self) -> str:
        """A few lines for people."""
        t0, t1 = self.time_span
        lines = [
            f"imported {self.source} -> {self.out}",
            f"  frames {self.frames}, with scan {self.scans}, with pose {self.poses}",
            f"  time span {t0:.3f} .. {t1:.3f} s ({t1 - t0:.3f} s)",
            f"  dropped {self.unsynced if self.dropped else 0} {_counts(self.dropped)}".rstrip(),
            f"  kept without pose/scan {self.unsynced if self.kept_without else 0} "
            f"{_counts(self.kept_without)}".rstrip(),
            f"  skipped {sum(self.skipped.values())} {_counts(self.skipped)}".rstrip(),
            f"  out of timestamp order (sorted) {self.reordered}",
        ]
        return "\n".join(lines + [f"  note: {n}" for n in self.notes])


def _counts(counts: dict) -> str:
    return "(" + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())) + ")" if counts else ""


def import_recording(
    recording: Recording,
    out: str | os.PathLike,
    *,
    trajectory: PoseTrack | None = None,
    labels: str | os.PathLike | None = None,
    map_yaml: str | os.PathLike | None = None,
    stride: int = 1,
    scan_tolerance: float = 0.05,
    max_pose_gap: float = 1.0,
    drop_unsynced: bool = False,
    hfov: float | None = None,
    png: str = "fast",
    workers: int = 2,
    progress: Callable[[int], None] | None = None,
) -> ImportSummary:
    """Import ``recording`` into the Sequence folder ``out``.

    Parameters
    ----------
    recording : Recording
        A reader from :mod:`pliss.io` (image folder, video, CARMEN log, bag).
    out : path-like
        The Sequence folder to create (replaced only when the new one is complete).
    trajectory : PoseTrack, optional
        Poses that replace the recording's own (e.g. a TUM file from SLAM).
    labels : path-like, optional
        Per-frame label CSV (:func:`read_label_csv`); every frame must have a label.
    map_yaml : path-like, optional
        A map_server map copied into the Sequence.
    stride : int
        Keep every ``stride``-th image.
    scan_tolerance : float
        Seconds: a frame takes the nearest scan at most this far in time.
    max_pose_gap : float
        Seconds: no pose is interpolated across a longer gap between poses.
    drop_unsynced : bool
        Drop frames without a pose (or scan) when the recording has poses (or scans);
        otherwise keep them with ``nan`` poses / ``nan`` ranges. Counted either way.
    hfov : float, optional
        Camera horizontal field of view in radians, when the recording does not say.
    png : {"fast", "compact", "small"}
        Frame PNG preset (``PNG_PRESETS``): speed against size on disk.
    workers : int
        Threads encoding frames.
    progress : callable, optional
        Called with ``1`` per image read.
    """
    stride = int(check_positive(stride, "stride", integer=True))
    check_positive(scan_tolerance, "scan_tolerance", strict=False)
    check_choice(png, "png", PNG_PRESETS)
    out = Path(os.path.abspath(out))  # "." has a parent to work beside
    # Read the map and the label CSV first: a bad file fails before any work.
    grid = read_map(map_yaml) if map_yaml is not None else None
    label_table = read_label_csv(labels) if labels is not None else None
    made = [p for p in out.parents if not p.exists()]  # deepest first: removed on error
    make_parent(out)  # a file in the way is named, before the scratch folder is made
    try:
        scratch_name = f"{out.name}-scratch"  # the scans spooled while the frames are read
        warn_leftovers(out.parent / scratch_name, prefix=scratch_name)
        with tempfile.TemporaryDirectory(prefix=f".{scratch_name}.", suffix=".tmp",
                                         dir=out.parent) as scratch:
            spool = ScanSpool(scratch)
            try:
                with SequenceWriter(out, n_frames=None, frame_rate=0.0,
                                    png_params=PNG_PRESETS[png]) as writer:
                    return _write(recording, writer, spool, Path(scratch),
                                  trajectory=trajectory, labels=(labels, label_table),
                                  grid=grid, stride=stride,
                                  scan_tolerance=scan_tolerance, max_pose_gap=max_pose_gap,
                                  drop_unsynced=drop_unsynced, hfov=hfov, workers=workers,
                                  progress=progress, out=out)
            finally:
                spool.close()
    except BaseException:
        for folder in made:  # the folders this import made for --out, if still empty
            with contextlib.suppress(OSError):
                folder.rmdir()
        raise


def _write(recording, writer, spool: ScanSpool, scratch: Path, *, trajectory, labels, grid,
           stride, scan_tolerance, max_pose_gap, drop_unsynced, hfov, workers, progress,
           out) -> ImportSummary:
    skipped: Counter = Counter()
    first_skipped: dict[str, str] = {}
    times, keys, indices, shape = _write_frames(recording.read(spool, stride), writer, workers,
                                                progress, skipped, recording.name, first_skipped)
    tracks = recording.tracks
    skipped.update(tracks.skipped)
    notes = list(tracks.notes)
    notes += [f"images skipped ({reason}): {skipped[reason]}, the first {key!r}"
              for reason, key in first_skipped.items()]
    if recording.has_images and shape is not None:
        _set_camera(writer, shape, tracks, hfov, notes)
    declared = recording.expected_frames if recording.has_images else None
    if declared and len(times) < -(-declared // stride):
        notes.append(f"{len(times)} of the {-(-declared // stride)} frames the recording "
                     "declares were read (a truncated file, images that did not decode, or a "
                     "video whose frame count is an estimate)")
    track = trajectory if trajectory is not None else tracks.poses
    _check_track(track, "the trajectory" if trajectory is not None else "the recording's poses",
                 recording.name)
    if tracks.laser is not None:
        _check_laser(tracks.laser, recording.name)
    has_poses = track is not None and len(track) > 0
    if not has_poses:
        notes.append("no poses in the recording: poses.csv holds timestamps with nan poses")
        track = PoseTrack(np.zeros(0), np.zeros((0, 3)))
    if not recording.has_images:
        notes.append("no images: the laser scans are the frames")
        indices = list(range(0, len(spool), stride))
        times, keys = spool.times[indices], [str(i) for i in indices]
    _check_frame_times(times, keys, recording.name, notes)
    # Every frame is decided at once, vectorised: pose, scan, keep or drop.
    poses, has_pose = PoseInterpolator(track, max_gap=max_pose_gap)(times)
    needs_scan = recording.has_images and len(spool) > 0
    if needs_scan:
        scan_index = NearestMatcher(spool.times, tolerance=scan_tolerance)(times)
    else:
        scan_index = np.asarray(indices if len(spool) else np.full(len(times), -1), dtype=int)
    lacks = {"no pose": ~has_pose if has_poses else np.zeros(len(times), bool),
             "no scan": scan_index < 0 if needs_scan else np.zeros(len(times), bool)}
    counts = {reason: int(mask.sum()) for reason, mask in lacks.items() if mask.any()}
    keep = ~(lacks["no pose"] | lacks["no scan"]) if drop_unsynced else np.ones(len(times), bool)
    kept = np.flatnonzero(keep)
    if len(kept) == 0:
        what = ("no image and no laser scan was read" if not len(times)
                else "no frame survived --drop-unsynced")
        raise PlissInputError(f"nothing to import: {what} (skipped {dict(skipped)}, without "
                              f"pose/scan {counts}; notes {notes})", source=recording.name)
    order = kept[np.argsort(times[kept], kind="stable")]
    reordered = int(np.count_nonzero(order != kept))
    if recording.has_images and (reordered or len(kept) < len(times)):
        writer.reorder_frames(order)
    times, poses, scan_index = times[order], poses[order], scan_index[order]
    keys, indices = [keys[i] for i in order], [indices[i] for i in order]
    writer.set_n_frames(len(times), frame_rate=median_rate(times))
    writer.write_poses(times, poses)
    if len(spool):
        writer.write_scans(_gather_scans(spool, scan_index, scratch), tracks.laser)
    if labels[1] is not None:
        room_ids, categories, names, note = frame_labels(*labels, keys, indices, times)
        notes += [note] if note else []
        writer.write_labels(room_ids, categories)
        writer.meta["label_names"] = names
    if grid is not None:
        writer.write_map(grid)
    writer.meta["source"] = {"path": recording.name, "frames_digest": writer.frames_digest(),
                             "skipped": dict(skipped), "notes": notes}
    return ImportSummary(
        source=recording.name, out=str(out), frames=len(times),
        scans=int(np.count_nonzero(scan_index >= 0)),
        poses=int(np.count_nonzero(np.isfinite(poses[:, 0]))),
        dropped=counts if drop_unsynced else {}, kept_without={} if drop_unsynced else counts,
        skipped=dict(skipped), reordered=reordered,
        time_span=(float(times[0]), float(times[-1])), notes=tuple(notes),
        unsynced=int(np.count_nonzero(lacks["no pose"] | lacks["no scan"])))


def _write_frames(items, writer, workers, progress, skipped, source: str,
                  first_skipped: dict):
    """Stream images into numbered frames on a few threads; each reason an image is skipped
    for is counted in ``skipped`` and its first image's key kept in ``first_skipped``.

    Returns ``times (N,)``, ``keys``, ``indices`` and the first image's shape (or None).
    """
    times, keys, indices, shape = [], [], [], None
    pending: deque = deque()
    with ThreadPoolExecutor(max_workers=max(1, int(workers))) as pool:
        for item in items:
            if progress is not None:
                progress(1)
            if item.image is None:
                reason = item.skip_reason or "image failed to decode"
                skipped[reason] += 1
                first_skipped.setdefault(reason, item.key)
                continue
            shape = shape or item.image.shape
            if item.image.shape != shape:
                raise PlissInputError(
                    f"image {item.key!r} is {item.image.shape[1]}x{item.image.shape[0]}, the "
                    f"first {shape[1]}x{shape[0]}: a Sequence's frames have one size",
                    source=source)
            pending.append(pool.submit(writer.write_frame, len(times), item.image))
            times.append(item.t), keys.append(item.key), indices.append(item.index)
            while len(pending) >= IN_FLIGHT or (pending and pending[0].done()):
                pending.popleft().result()
        for future in pending:
            future.result()
    return np.asarray(times, dtype=float), keys, indices, shape


def _check_frame_times(times: np.ndarray, keys: list[str], source: str,
                       notes: list[str]) -> None:
    """Frame times must be finite, and not all one (the Sequence's clock); frames sharing a
    time with another are noted."""
    bad = np.flatnonzero(~np.isfinite(times))
    if bad.size:
        raise PlissInputError(f"frame {keys[bad[0]]!r}: time {times[bad[0]]}; expected finite "
                              "seconds", source=source)
    order = np.argsort(times, kind="stable")
    same = np.flatnonzero(np.diff(times[order]) == 0)
    if len(times) > 1 and same.size == len(times) - 1:
        raise PlissInputError(f"all {len(times)} frames have the time {times[0]} s; expected "
                              "times that advance", source=source)
    if same.size:
        a, b = keys[order[same[0]]], keys[order[same[0] + 1]]
        notes.append(f"{same.size} frame(s) share their time with another, first {a!r} and "
                     f"{b!r} at {times[order[same[0]]]} s")
    steps = np.diff(times[order])
    if steps.size >= 2:
        moving = steps[steps > 0]  # frames sharing a time are no step
        widest, typical = int(np.argmax(steps)), float(np.median(moving)) if moving.size else 0.0
        said = any("leave a gap" in note for note in notes)  # the names' clock said it
        if steps[widest] > max(10.0 * typical, 2.0) and not said:  # stopped, or frames lost
            notes.append(f"the frames leave a gap of {steps[widest]:.3g} s (the median step "
                         f"{typical:.3g} s) after {keys[order[widest]]!r}")


def _check_track(track: PoseTrack | None, what: str, source: str) -> None:
    if track is None or not len(track):
        return
    values = np.column_stack([track.times, track.poses])
    if not np.isfinite(values).all():
        row = int(np.flatnonzero(~np.isfinite(values).all(axis=1))[0])
        raise PlissInputError(f"{what}: pose {row} (t = {track.times[row]}) is "
                              f"{track.poses[row].tolist()}; expected finite times, x, y, yaw",
                              source=source)


def _check_laser(laser, source: str) -> None:
    fine = (np.isfinite([laser.angle_min, laser.angle_increment, laser.range_min,
                         laser.range_max]).all() and laser.n_beams >= 1
            and (laser.angle_increment != 0 or laser.n_beams == 1)
            and 0 <= laser.range_min <= laser.range_max)
    if not fine:
        raise PlissInputError(f"the laser's description {laser}: expected finite angles and "
                              "ranges, a non-zero increment between beams, at least one beam "
                              "and 0 <= range_min <= range_max", source=source)


def _set_camera(writer, shape: tuple, tracks: Tracks, hfov, notes: list[str]) -> None:
    hfov = hfov if hfov is not None else tracks.hfov
    if hfov is None:
        notes.append("camera block absent: no CameraInfo gives the field of view (--hfov-deg)")
        return
    height, width = shape[:2]
    writer.set_camera(CameraInfo(width=int(width), height=int(height), hfov=float(hfov),
                                 mount=tracks.camera_mount or Mount()))


def _gather_scans(spool: ScanSpool, index: np.ndarray, scratch: Path) -> np.ndarray:
    """``(T, B)`` float32 memory map: frame ``k`` gets scan ``index[k]`` (``nan`` row for -1)."""
    ranges = spool.ranges()
    out = np.lib.format.open_memmap(scratch / "frame_scans.npy", mode="w+", dtype=np.float32,
                                    shape=(len(index), ranges.shape[1]))
    for start in range(0, len(index), 1024):
        chunk = index[start:start + 1024]
        rows = ranges[np.maximum(chunk, 0)]
        rows[chunk < 0] = np.nan
        out[start:start + len(chunk)] = rows
    out.flush()
    return out
