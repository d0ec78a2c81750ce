"""Batch extraction: a Sequence or an image folder in, a table of histograms out.

Also the learning set of a codebook: descriptors sampled from a random subset of images (the
paper uses 500 random images). Images are resized as :class:`FeatureExtractor` documents (longer
side at most ``max_side``, never enlarged) both when learning and when extracting.

The histogram file (``.npz``, no pickled objects) holds ``histograms`` (T, D) int64, ``kind``,
``levels``, ``n_words``, ``frames`` (T,) str (file names), and, when the Sequence has a
``labels.csv``, ``labels`` (T,) str (categories) and ``room_ids`` (T,) int.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from collections.abc import Sequence as SequenceABC
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from pliss.errors import PlissInputError
from pliss.features.codebook import Codebook, learn_codebook
from pliss.features.images import limit_size, list_images, read_image
from pliss.features.registry import DEFAULT_MAX_SIDE, FeatureExtractor, get_kind
from pliss.io.npz import save_npz
from pliss.io.sequence import Sequence
from pliss.validation import SeedLike, as_generator, check_positive


class _FramePaths(SequenceABC):
    """A Sequence's frame files, named on demand (however many its ``n_frames`` says)."""

    def __init__(self, sequence: Sequence):
        self._sequence = sequence

    def __len__(self) -> int:
        return self._sequence.n_frames

    def __getitem__(self, index):
        if isinstance(index, slice):
            return [self[i] for i in range(*index.indices(len(self)))]
        if not -len(self) <= index < len(self):
            raise IndexError(index)
        return self._sequence.frame_path(int(index) % len(self))


class ImageSource:
    """The frames of a Sequence folder or the image files of a plain folder, in order.

    Parameters
    ----------
    path : path-like
        A Sequence (a folder with ``sequence.json`` and ``frames/``), a folder of images, or a
        single image file.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)
        self.sequence: Sequence | None = None
        if (self.path / "sequence.json").is_file():
            self.sequence = Sequence(self.path)
            self.sequence.require("frames")
            n = self.sequence.n_frames
            if n and not self.sequence.frame_path(n - 1).is_file():  # before any work
                raise PlissInputError(
                    f"sequence.json's n_frames is {n}, and frames/ has no frame {n - 1} "
                    f"({self.sequence.frame_path(n - 1).name})", source=str(self.path))
            self.files = _FramePaths(self.sequence)
        elif self.path.is_dir():
            self.files = list_images(self.path)
        elif self.path.is_file():
            self.files = [self.path]
        else:
            raise PlissInputError(
                "expected a Sequence folder, a folder of images or an image file; nothing is there",
                source=str(self.path),
            )

    def __len__(self) -> int:
        return len(self.files)

    def read(self, index: int) -> np.ndarray:
        """Image ``index`` as ``(H, W, 3)`` uint8 RGB."""
        if self.sequence is not None:
            return self.sequence.read_frame(index)
        return read_image(self.files[index])

    def labels(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(categories (T,) str, room_ids (T,) int)`` when the Sequence has ``labels.csv``."""
        if self.sequence is None or not self.sequence.has("labels.csv"):
            return None
        return (self.sequence.categories.astype(str), self.sequence.room_ids.astype(np.int64))


@dataclass(frozen=True)
class HistogramTable:
    """Histograms of a whole recording.

    Attributes
    ----------
    histograms : (T, D) int64
        One finest-level spatial-pyramid histogram per frame.
    kind : str
    levels : int
    n_words : int
    frames : (T,) str
        File name of each frame.
    labels : (T,) str or None
        Ground-truth category per frame, when known.
    room_ids : (T,) int or None
        Ground-truth room per frame, when known.
    """

    histograms: np.ndarray
    kind: str
    levels: int
    n_words: int
    frames: np.ndarray
    labels: np.ndarray | None = None
    room_ids: np.ndarray | None = None


def iter_histograms(source: ImageSource, extractor: FeatureExtractor, *,
                    progress: bool = True) -> Iterator[np.ndarray]:
    """Yield each frame's ``(D,)`` int64 histogram, with a progress bar on stderr."""
    for index in tqdm(range(len(source)), desc=f"{extractor.kind} features", unit="frame",
                      disable=not progress, leave=False):
        yield extractor.histogram(source.read(index), source=str(source.files[index]))


def extract_histograms(path: str | os.PathLike | ImageSource, extractor: FeatureExtractor, *,
                       progress: bool = True) -> HistogramTable:
    """Histograms of every frame of a Sequence or image folder.

    Parameters
    ----------
    path : path-like or ImageSource
    extractor : FeatureExtractor
    progress : bool
        Show a progress bar.

    Returns
    -------
    HistogramTable
    """
    source = path if isinstance(path, ImageSource) else ImageSource(path)
    histograms = np.empty((len(source), extractor.dimension), np.int64)
    for index, histogram in enumerate(iter_histograms(source, extractor, progress=progress)):
        histograms[index] = histogram
    labels = source.labels()
    return HistogramTable(
        histograms=histograms, kind=extractor.kind, levels=extractor.levels,
        n_words=extractor.n_words, frames=np.array([f.name for f in source.files], dtype=str),
        labels=None if labels is None else labels[0],
        room_ids=None if labels is None else labels[1],
    )


def save_histograms(path: str | os.PathLike, table: HistogramTable) -> None:
    """Write ``table`` to ``path`` as ``.npz`` (atomically, no pickle)."""
    arrays = {
        "histograms": table.histograms, "kind": np.array(table.kind),
        "levels": np.array(table.levels), "n_words": np.array(table.n_words),
        "frames": table.frames,
    }
    if table.labels is not None:
        arrays["labels"] = table.labels
        arrays["room_ids"] = table.room_ids
    save_npz(path, **arrays)


def sample_descriptors(
    sources: list[ImageSource], kind: str, *, n_images: int = 500, n_descriptors: int = 100_000,
    max_side: int | None = DEFAULT_MAX_SIDE, rng: SeedLike = None, progress: bool = True,
) -> np.ndarray:
    """Descriptors of ``kind`` from up to ``n_images`` images drawn at random from ``sources``.

    Each chosen image gives an equal share (``ceil(n_descriptors / n_images)``, all it has when
    fewer) drawn without replacement.

    Returns
    -------
    (N, D) float32
    """
    spec = get_kind(kind)
    if spec.descriptors is None:
        raise PlissInputError(
            f"kind: {kind!r} uses its {spec.natural_words} natural words and needs no codebook"
        )
    n_images = int(check_positive(n_images, "n_images", integer=True))
    n_descriptors = int(check_positive(n_descriptors, "n_descriptors", integer=True))
    if max_side is not None:
        max_side = int(check_positive(max_side, "max_side", integer=True))
        if max_side < spec.min_size:  # as FeatureExtractor: refused before any image is read
            raise PlissInputError(f"max_side (--max-side): expected at least {spec.min_size} "
                                  f"(one {kind} patch), got {max_side}")
    rng = as_generator(rng)
    catalogue = [(s, i) for s in sources for i in range(len(s))]
    if not catalogue:
        raise PlissInputError("images: expected at least one image, got none")
    chosen = rng.permutation(len(catalogue))[:n_images]
    share = -(-n_descriptors // len(chosen))
    parts = []
    for pick in tqdm(sorted(chosen), desc=f"{kind} descriptors", unit="image",
                     disable=not progress, leave=False):
        source, index = catalogue[pick]
        name = str(source.files[index])
        original = source.read(index)
        image = limit_size(original, max_side)
        if min(image.shape[:2]) < spec.min_size:
            shrunk = (f" (shrunk from {original.shape[1]}x{original.shape[0]} to max_side="
                      f"{max_side})" if image.shape != original.shape else "")
            raise PlissInputError(
                f"expected at least {spec.min_size}x{spec.min_size} pixels (one {kind} patch), "
                f"got {image.shape[1]}x{image.shape[0]}{shrunk}", source=name)
        descriptors = spec.descriptors(image)
        if len(descriptors) > share:
            descriptors = descriptors[rng.choice(len(descriptors), share, replace=False)]
        if not len(descriptors):
            raise PlissInputError(f"no {kind} descriptors in the image", source=name)
        parts.append(descriptors)
    return np.concatenate(parts).astype(np.float32, copy=False)


def learn_codebook_from_images(
    paths: list[str | os.PathLike], kind: str, *, n_words: int = 256, n_images: int = 500,
    n_descriptors: int = 100_000, max_side: int | None = DEFAULT_MAX_SIDE, rng: SeedLike = None,
    progress: bool = True,
) -> Codebook:
    """Learn a ``kind`` codebook of ``n_words`` words from images, folders or Sequences.

    Parameters
    ----------
    paths : list of path
        Image files, folders of them, or Sequence folders.
    kind : str
        A feature kind with learnt words (``sift``, ``centrist5``, ``texton``).
    n_words : int
        Words K of the codebook (k-means centres).
    n_images : int
        Images sampled from all of ``paths`` (all when fewer).
    n_descriptors : int
        Descriptors sampled from those images for k-means.
    max_side : int or None
        Images are shrunk to this longest side first, as the features are extracted.
    rng : int or Generator, optional
        One seed chooses the images, the descriptors and the k-means start, so it reproduces
        the codebook.
    progress : bool
        Show a progress bar while images are read.

    Returns
    -------
    Codebook
    """
    rng = as_generator(rng)
    sources = [ImageSource(p) for p in paths]
    descriptors = sample_descriptors(
        sources, kind, n_images=n_images, n_descriptors=n_descriptors, max_side=max_side,
        rng=rng, progress=progress,
    )
    return learn_codebook(descriptors, kind=kind, n_words=n_words,
                          standardise=get_kind(kind).standardise, rng=rng)
