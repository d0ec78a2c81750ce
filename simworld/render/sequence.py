"""Rendering into Sequences: the renderer behind ``write_sequence``'s seam, and re-rendering.

:class:`SequenceRenderer` is what :func:`simworld.sequence_writer.write_sequence` takes as
``render``: it has a ``camera`` and ``render(home, pose) -> RenderedFrame`` (the RGB frame and
the share of pixels showing each room). It builds one :class:`HomeRenderer` per home and
counts frames, so frame ``k``'s sensor noise depends only on the seed and ``k``.

:func:`render_sequence` adds ``frames/``, ``viewed.npz`` and the ``render`` block of
``sequence.json`` (how the frames were drawn) to an existing Sequence (image-less or not) of a
known home, through a temporary copy renamed into place.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_directory
from pliss.io.sequence import CameraInfo, Mount, Sequence, SequenceWriter
from pliss.validation import as_generator
from simworld.render.camera import camera_from_degrees, check_camera
from simworld.render.renderer import HomeRenderer, viewed_fractions


class SequenceRenderer:
    """A renderer for :func:`simworld.sequence_writer.write_sequence`.

    Parameters
    ----------
    camera : pliss.io.CameraInfo
    backend : {"auto", "egl", "osmesa"}
    preset : {"easy", "hard"}
    rng : int or numpy.random.Generator, optional
        Seed of the home's look (materials, lighting) and the sensor noise.
    noise_std, blur_sigma : float
        Sensor noise (grey levels) and blur (pixels); see :class:`HomeRenderer`.
    """

    def __init__(self, camera: CameraInfo, *, backend: str = "auto", preset: str = "easy",
                 rng=None, noise_std: float = 0.0, blur_sigma: float = 0.0):
        self.camera = check_camera(camera)
        self.backend = backend
        self.preset = preset
        self.noise_std = noise_std
        self.blur_sigma = blur_sigma
        self._seed = int(as_generator(rng).integers(2**62))
        self._home = None
        self._renderer: HomeRenderer | None = None
        self._frame = 0

    def renderer_for(self, home) -> HomeRenderer:
        """The :class:`HomeRenderer` of ``home`` (built on first use, the previous one freed)."""
        if self._home is not home:
            self.close()
            self._renderer = HomeRenderer(
                home, self.camera, backend=self.backend, preset=self.preset, rng=self._seed,
                noise_std=self.noise_std, blur_sigma=self.blur_sigma)
            self._home, self._frame = home, 0
        return self._renderer

    def provenance(self, home) -> dict:
        """The ``render`` block ``write_sequence`` stores in ``sequence.json``.

        Returns
        -------
        dict
            :meth:`HomeRenderer.provenance` of ``home``'s renderer (built if not yet).
        """
        return self.renderer_for(home).provenance()

    def render(self, home, pose):
        """One frame for ``write_sequence``: a ``RenderedFrame(rgb, viewed)``."""
        from simworld.sequence_writer import RenderedFrame

        renderer = self.renderer_for(home)
        result = renderer.render(np.asarray(pose, dtype=float), frame=self._frame)
        self._frame += 1
        return RenderedFrame(rgb=result.color, viewed=renderer.viewed_fractions(result))

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
        self._renderer, self._home = None, None


def sequence_renderer(home=None, *, rng=None, width: int = 320, height: int = 240,
                      fov: float = 65.0, backend: str = "auto", preset: str = "easy",
                      noise_std: float = 0.0, blur_sigma: float = 0.0,
                      mount: Mount | None = None) -> SequenceRenderer:
    """The renderer ``simworld generate`` hands to ``write_sequence``.

    Parameters
    ----------
    home : simworld.home.Home, optional
        Unused (a renderer serves any home); accepted so call sites can name it.
    rng : int or numpy.random.Generator, optional
    width, height : int
        Pixels.
    fov : float
        Horizontal field of view in degrees (65 as on Albert-B; 100 as in the VSLAM runs).
    backend, preset, noise_std, blur_sigma
        As for :class:`SequenceRenderer`.
    mount : Mount, optional
        The camera on the robot (default 1.2 m up, level).
    """
    camera = camera_from_degrees(width, height, fov, mount=mount)
    return SequenceRenderer(camera, backend=backend, preset=preset, rng=rng,
                            noise_std=noise_std, blur_sigma=blur_sigma)


def render_sequence(sequence_dir: str | os.PathLike, home, *, camera: CameraInfo | None = None,
                    backend: str = "auto", preset: str = "easy", rng=None,
                    noise_std: float = 0.0, blur_sigma: float = 0.0) -> Path:
    """Render the frames of an existing Sequence and add ``frames/``, ``viewed.npz`` and the
    ``render`` block of ``sequence.json``.

    Parameters
    ----------
    sequence_dir : path-like
        A Sequence folder with ``poses.csv``.
    home : simworld.home.Home
        The home the Sequence was recorded in (its room ids index ``viewed.npz``).
    camera : CameraInfo, optional
        Defaults to the Sequence's own ``camera`` block; when given, it replaces that block.
    backend, preset, rng, noise_std, blur_sigma
        As for :class:`HomeRenderer`.

    Returns
    -------
    Path
        The Sequence folder, now with frames; it is replaced only once complete.
    """
    sequence = Sequence(sequence_dir)
    recorded = sequence.camera
    if camera is not None and recorded not in (None, camera) and sequence.has("features.npz"):
        raise PlissInputError(
            f"camera: the Sequence's features.npz visibility was computed for {recorded}; "
            f"rendering with {camera} would contradict it (write the Sequence again instead)",
            source=str(sequence.path))
    camera = camera or sequence.camera
    if camera is None:
        raise PlissInputError("no camera block in sequence.json and no camera given",
                              source=str(sequence.path / "sequence.json"))
    rooms = sequence.rooms if sequence.has("rooms.geojson") else None
    if rooms is not None and len(rooms) != len(home.rooms):
        raise PlissInputError(f"rooms.geojson has {len(rooms)} rooms, the home {len(home.rooms)}: "
                              "not the home of this Sequence", source=str(sequence.path))
    poses = sequence.poses
    with atomic_directory(sequence.path, marker="sequence.json") as tmp:
        shutil.copytree(sequence.path, tmp, dirs_exist_ok=True)
        shutil.rmtree(tmp / "frames", ignore_errors=True)
        (tmp / "frames").mkdir()
        writer = SequenceWriter(tmp, n_frames=sequence.n_frames, frame_rate=sequence.frame_rate)
        writer.tmp = tmp  # write into the copy with the writer's own frame and npz formats
        fractions = np.zeros((len(poses), len(home.rooms)))
        with HomeRenderer(home, camera, backend=backend, preset=preset, rng=rng,
                          noise_std=noise_std, blur_sigma=blur_sigma) as renderer:
            for k, pose in enumerate(poses):
                result = renderer.render(pose, frame=k)
                writer.write_frame(k, result.color)
                fractions[k] = viewed_fractions(result.room_ids, len(home.rooms))
            drawn = renderer.provenance()
        writer.write_viewed(fractions, np.arange(len(home.rooms)))
        meta = dict(sequence.meta)
        meta["camera"] = json.loads(json.dumps(_camera_block(camera)))
        meta["render"] = drawn
        (tmp / "sequence.json").write_text(json.dumps(meta, indent=2), encoding="utf-8")
    return sequence.path


def _camera_block(camera: CameraInfo) -> dict:
    from dataclasses import asdict

    return asdict(camera)
