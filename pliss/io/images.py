"""Image folders: frames in any common format, timestamps from a CSV, the names or a rate.

The VPC-like layout (one folder per home and floor, images inside) is found by
:func:`find_image_folders`; each leaf folder becomes one Sequence. Images are decoded one at a
time; one that fails to decode is skipped and counted, never silently dropped.
"""

from __future__ import annotations

import csv
import os
import re
from collections.abc import Iterator
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.image_file import decode_image
from pliss.io.recording import FrameItem, ScanSpool, Tracks
from pliss.io.text import csv_text

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".pgm", ".ppm", ".webp")
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
_UNIT_NAMES = {"s": "seconds", "ms": "milliseconds", "us": "microseconds", "ns": "nanoseconds"}
NAME_TIME_UNITS = (*TIME_UNITS, "clock")
"""How a file name gives its time (:func:`time_from_name`)."""
_NUMBER = re.compile(r"\d+(?:\.\d+)?")
# A time of day: one separator throughout (or none); a fraction of a second after "." or ","
# (or after the separator, as 3, 6 or 9 digits); a zone, Z or +HH:MM.
_ZONE = r"(?P<z>Z|(?P<zs>[+-])(?P<zh>\d{2}):?(?P<zm>\d{2}))?(?!\d)"
_CLOCK = re.compile(r"(?<!\d)(?P<h>\d{1,2})(?P<sep>[-_:.])(?P<m>\d{2})(?P=sep)(?P<s>\d{2})"
                    r"(?:[.,](?P<f>\d+)|(?P=sep)(?P<f2>\d{9}|\d{6}|\d{3}))?" + _ZONE)
_COMPACT_CLOCK = re.compile(r"(?<!\d)(?P<h>\d{2})(?P<m>\d{2})(?P<s>\d{2})(?:[.,](?P<f>\d+))?"
                            + _ZONE)
_DATE = re.compile(r"(?<!\d)(?P<y>\d{4})(?P<sep>[-_.]?)(?P<mo>\d{2})(?P=sep)(?P<d>\d{2})"
                   r"[T_ .-]?$")


def natural_key(name: str) -> list:
    """Sort key that puts ``img2`` before ``img10``."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


def list_images(folder: str | os.PathLike) -> list[Path]:
    """Image files directly in ``folder``, in natural name order; hidden files (a leading dot,
    as macOS's ``._`` companions of copied images) are not images."""
    folder = Path(folder)
    named = [p for p in folder.iterdir()
             if p.suffix.lower() in IMAGE_SUFFIXES and not p.name.startswith(".")]
    broken = [p for p in named if p.is_symlink() and not p.exists()]
    if broken:
        raise PlissInputError("a link to nothing (a broken symlink)", source=str(broken[0]))
    files = [p for p in named if p.is_file()]
    return sorted(files, key=lambda p: natural_key(p.name))


def find_image_folders(root: str | os.PathLike) -> list[Path]:
    """Every folder under ``root`` (itself included) that holds images, sorted."""
    root = Path(root)
    if not root.is_dir():
        raise PlissInputError("expected a folder of images", source=str(root))
    found = [p for p in [root, *root.rglob("*")] if p.is_dir() and list_images(p)]
    return sorted(found, key=lambda p: natural_key(str(p.relative_to(root))))


def time_from_name(path: Path, *, unit: str = "s") -> float:
    """The time in the file's stem, as seconds.

    Parameters
    ----------
    path : Path
    unit : {"s", "ms", "us", "ns", "clock"}
        ``s`` .. ``ns``: the stem's last number in that unit (``img_1700000000.250``).
        ``clock``: its last time of day, ``HH-MM-SS[.fff]`` (the separators ``-``, ``_``,
        ``:`` or ``.`` alike, or none: ``HHMMSS``; a zone ``Z`` or ``+HH:MM`` after it), as
        seconds since midnight, or since 1970-01-01 UTC when a date ``YYYY-MM-DD`` (or
        ``YYYYMMDD``, ``YYYY_MM_DD``) comes before it (``2026-12-24_12-00-58.125``,
        ``IMG_20261224_120058``). Without a date, an image folder whose names run through
        midnight is ordered across it (:func:`through_midnight`, said in the import's
        notes); a CARMEN log's images need a date (the log's times are since 1970).

    Raises
    ------
    PlissInputError
        No time in the name; or, with a unit, a name that ends in what looks like a time of
        day, whose last number (its seconds) would put the frames out of order.
    """
    if unit == "clock":
        return _clock_from_name(path)
    numbers = _NUMBER.findall(path.stem)
    if not numbers:
        raise PlissInputError(
            "expected a timestamp in the file name (or give a timestamps CSV or a frame rate)",
            source=str(path))
    if (clock := _final_clock(path.stem)) is not None:
        raise PlissInputError(
            f"the file name ends in what looks like a time of day ({clock.group(0)!r}), not "
            f"one number of {_UNIT_NAMES[unit]}: give --time-unit clock (time_unit='clock'), "
            "a timestamps CSV or a frame rate", source=str(path))
    return float(numbers[-1]) * TIME_UNITS[unit]


def _last_match(pattern: re.Pattern, text: str) -> re.Match | None:
    """The match of ``pattern`` that starts last in ``text`` (matches may overlap: in
    ``2026-12-24-12-00-58`` the time is ``12-00-58``, not ``12-24-12``)."""
    for start in range(len(text) - 1, -1, -1):
        if found := pattern.match(text, start):
            return found
    return None


def _final_clock(stem: str) -> re.Match | None:
    """The time of day a stem ends in (no digit after it): separated, or compact after a
    date (``IMG_20261224_120058``; a bare six-digit number is a frame number)."""
    for pattern, dated in ((_CLOCK, False), (_COMPACT_CLOCK, True)):
        found = _last_match(pattern, stem)
        if (found is not None and not re.search(r"\d", stem[found.end():])
                and (not dated or _DATE.search(stem[:found.start()]))):
            return found
    return None


def _clock_from_name(path: Path) -> float:
    """``time_from_name(path, unit="clock")``."""
    return _clock_time(path)[0]


def _clock_time(path: Path) -> tuple[float, bool]:
    """The time in a clock name, as seconds, and whether the name gives its date."""
    clock = _last_match(_CLOCK, path.stem) or _last_match(_COMPACT_CLOCK, path.stem)
    if clock is None:
        raise PlissInputError(
            "expected a time of day HH-MM-SS (or HHMMSS) in the file name for --time-unit "
            "clock", source=str(path))
    hours, minutes, seconds = (int(clock.group(k)) for k in ("h", "m", "s"))
    if hours > 23 or minutes > 59 or seconds > 59:
        raise PlissInputError(f"the time of day {clock.group(0)!r} in the file name: expected "
                              "hours 0-23, minutes and seconds 0-59", source=str(path))
    fraction = clock.group("f") or clock.groupdict().get("f2") or "0"
    t = 3600.0 * hours + 60.0 * minutes + seconds + float(f"0.{fraction}")
    if clock.group("zs"):  # local time at that offset from UTC
        offset = 3600 * int(clock.group("zh")) + 60 * int(clock.group("zm"))
        t -= offset if clock.group("zs") == "+" else -offset
    date = _DATE.search(path.stem[:clock.start()])
    if date is None:
        return t, False
    try:
        day = datetime(*(int(date.group(k)) for k in ("y", "mo", "d")), tzinfo=UTC)
    except ValueError as exc:
        raise PlissInputError(f"the date {date.group(0)!r} in the file name: {exc}",
                              source=str(path)) from None
    return day.timestamp() + t, True


_DAY = 86_400.0


def through_midnight(times: np.ndarray) -> np.ndarray:
    """Which frames of a recording named by times of day without a date follow midnight.

    Parameters
    ----------
    times : (T,) float
        Seconds since midnight, in any order.

    Returns
    -------
    (T,) bool
        The frames after midnight when the times read as one recording through it: sorted,
        they show a gap of more than half a day (the day between the recording's end and
        its start), and across midnight the last frame before it and the first after lie
        within ten median frame steps, and at least a minute, of each other. All False
        otherwise (a recording of under three frames too).
    """
    times = np.asarray(times, dtype=float)
    after = np.zeros(times.shape, dtype=bool)
    if times.size < 3:
        return after
    ordered = np.sort(times)
    gaps = np.diff(ordered)
    cut = int(np.argmax(gaps))
    wrap = ordered[0] + _DAY - ordered[-1]
    step = float(np.median(np.delete(gaps, cut)))
    if gaps[cut] <= _DAY / 2 or not 0.0 <= wrap <= max(10.0 * step, 60.0):
        return after
    return times <= ordered[cut]


def _largest_gap(times: np.ndarray) -> tuple[float, float]:
    """The largest gap between consecutive times of day (sorted) and the median step."""
    gaps = np.diff(np.sort(times))
    return (float(gaps.max()), float(np.median(gaps))) if gaps.size else (0.0, 0.0)


def read_timestamps_csv(path: str | os.PathLike, key: str = "file") -> dict[str, float]:
    """``file,t`` CSV (seconds) -> ``{file name: t}`` (``key``: the first column's name,
    ``frame`` for a video's frame numbers)."""
    path = Path(path)
    try:
        with csv_text(path) as handle:
            reader = csv.DictReader(handle)
            if not {key, "t"} <= set(reader.fieldnames or []):
                raise PlissInputError(f"expected header {key},t; got {reader.fieldnames}",
                                      source=str(path))
            table, lines = {}, {}
            for row in reader:
                line = reader.line_num  # the file's own line, blank lines counted
                if None in row or None in row.values():
                    raise PlissInputError(f"line {line}: expected {len(reader.fieldnames)} "
                                          f"fields ({','.join(reader.fieldnames)})",
                                          source=str(path))
                try:
                    t = float(row["t"])
                except ValueError:
                    t = np.nan
                if not np.isfinite(t):
                    raise PlissInputError(f"line {line}, column 't': expected finite seconds, "
                                          f"got {row['t']!r}", source=str(path))
                name = row[key].strip()
                if name in table and table[name] != t:
                    raise PlissInputError(f"line {line}: {name!r} has another time on line "
                                          f"{lines[name]}", source=str(path))
                table[name], lines[name] = t, line
            return table
    except csv.Error as exc:
        raise PlissInputError(f"not a CSV file ({exc})", source=str(path)) from None


class ImageFolderRecording:
    """One folder of frames.

    Parameters
    ----------
    folder : path-like
    timestamps : path-like, optional
        ``file,t`` CSV; every image must be listed.
    frame_rate : float, optional
        Hz: frame ``k`` (natural name order) is at ``k / frame_rate`` s.
    time_unit : {"s", "ms", "us", "ns", "clock"}
        How the file names give the times when neither of the above is given: their last
        number in that unit, or their time of day (:func:`time_from_name`).
    """

    def __init__(self, folder: str | os.PathLike, *, timestamps: str | os.PathLike | None = None,
                 frame_rate: float | None = None, time_unit: str = "s"):
        self.folder = Path(folder)
        self.name = str(self.folder)
        if not self.folder.is_dir():
            raise PlissInputError("expected a folder of images", source=self.name)
        if time_unit not in NAME_TIME_UNITS:
            raise PlissInputError(f"time_unit: expected one of {list(NAME_TIME_UNITS)}, got "
                                  f"{time_unit!r}")
        self.files = list_images(self.folder)
        if not self.files:
            raise PlissInputError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in the folder",
                                  source=self.name)
        self.notes: list[str] = []
        if timestamps is not None:
            table = read_timestamps_csv(timestamps)
            missing = [p.name for p in self.files if p.name not in table]
            if missing:
                raise PlissInputError(f"no timestamp for {len(missing)} image(s), first "
                                      f"{missing[:3]}", source=str(timestamps))
            self.times = np.array([table[p.name] for p in self.files])
            unused = sorted(set(table) - {p.name for p in self.files})
            if unused:  # said, not silently ignored
                self.notes.append(f"{len(unused)} timestamp row(s) name no image of the "
                                  f"folder, first {unused[:3]} ({timestamps})")
        elif frame_rate is not None:
            self.times = np.arange(len(self.files)) / float(frame_rate)
        elif time_unit == "clock":
            clocks = [_clock_time(p) for p in self.files]
            self.times = np.array([t for t, _ in clocks])
            dated = [p.name for p, (_, d) in zip(self.files, clocks, strict=True) if d]
            if dated and len(dated) < len(self.files):
                undated = next(p.name for p, (_, d) in zip(self.files, clocks, strict=True)
                               if not d)
                raise PlissInputError(
                    f"the file names mix a date and time of day ({dated[0]!r}) with a time of "
                    f"day alone ({undated!r}): name every file with its date, or give "
                    "--timestamps", source=self.name)
            if not dated:
                self._order_through_midnight()
        else:
            self.times = np.array([time_from_name(p, unit=time_unit) for p in self.files])
            self._note_frame_numbers(time_unit)
        self.has_images = True
        self.expected_frames = len(self.files)
        self.tracks = Tracks(notes=list(self.notes))

    def _note_frame_numbers(self, time_unit: str) -> None:
        """Names that count the frames (``frame_000100``, ``frame_000101``, ...) are read as
        times in ``time_unit`` as asked; say so, since a frame counter is the likelier."""
        names = [_NUMBER.findall(p.stem)[-1] for p in self.files]
        if not all(name.isdigit() for name in names):
            return
        numbers = np.array([int(name) for name in names])
        steps = np.diff(numbers)
        # A small counter, not seconds since 1970 a second apart (cam_1700000000, ...).
        if len(steps) >= 2 and numbers[0] < 1e6 and np.all(steps == 1):
            self.notes.append(
                f"the file names count the frames one by one ({numbers[0]:.0f} .. "
                f"{numbers[-1]:.0f}), read as {_UNIT_NAMES[time_unit]} as asked: one frame a "
                f"{_UNIT_NAMES[time_unit].rstrip('s')}; if they number the frames, give "
                "--frame-rate HZ")

    def _order_through_midnight(self) -> None:
        """Undated times of day of a recording through midnight: the frames after it go
        last, a day later (:func:`through_midnight`); said in the import's notes, as is a
        long gap the times leave otherwise."""
        after = through_midnight(self.times)
        if not after.any():
            gap, step = _largest_gap(self.times)
            if gap > max(10.0 * step, 60.0):
                self.notes.append(
                    f"the file names' times of day leave a gap of {gap / 3600:.2f} h; without "
                    "a date they are ordered within one day: if the recording ran through "
                    "midnight, name the files with a date or give --timestamps")
            return
        first = self.files[int(np.flatnonzero(after)[np.argmin(self.times[after])])]
        times = np.where(after, self.times + _DAY, self.times)
        order = np.argsort(times, kind="stable")
        self.files = [self.files[i] for i in order]
        self.times = times[order]
        self.notes.append(
            f"the file names' times of day run through midnight: the {int(after.sum())} "
            f"frame(s) from {first.name} on come last, a day later (a guess from the names: "
            "name the files with a date, or give --timestamps, if it is wrong); frames are "
            "numbered in this order, as a labels CSV by frame number must be")

    def read(self, spool: ScanSpool, stride: int) -> Iterator[FrameItem]:
        """Decode every ``stride``-th image in time order, which is the names' order but
        across midnight (an image folder has no scans)."""
        self.tracks = Tracks(notes=list(self.notes))
        for index in range(0, len(self.files), stride):
            path = self.files[index]
            yield read_image_item(path, float(self.times[index]), key=path.name, index=index)


def read_image_item(path: Path, t: float, *, key: str, index: int) -> FrameItem:
    """Decode one image file into a :class:`FrameItem` (``image=None`` if it will not decode)."""
    image, why = decode_image(path)
    if image is None:  # counted by the reason's first words ("truncated", "an empty file")
        reason = why.split(" (")[0].split(":")[0]
        return FrameItem(t, None, key, f"image failed to decode: {reason}", index)
    return FrameItem(t, image, key, "", index)
