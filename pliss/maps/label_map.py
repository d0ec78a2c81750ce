"""The whole map-labeling pipeline as one function: viewed areas, accumulation, CRF."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pliss.errors import PlissInputError
from pliss.io.mapserver import GridGeometry
from pliss.io.sequence import LabelGrid, Mount, Sequence
from pliss.maps.accumulate import Accumulation, GridAccumulator, check_distributions
from pliss.maps.alpha_expansion import alpha_expansion
from pliss.maps.crf import build_energy
from pliss.maps.grid import cell_factor, coarsen_geometry, feature_geometry, refine_labels
from pliss.maps.poses import camera_poses, check_inside
from pliss.maps.regions import DEFAULT_DOOR_WIDTH, label_by_region, map_regions
from pliss.maps.viewed_laser import LaserViewedArea
from pliss.maps.viewed_vslam import FeatureFanViewedArea, TrapeziumViewedArea
from pliss.validation import check_array, check_choice, check_positive

FEATURE_VIEWS = {"vslam": TrapeziumViewedArea, "vslam-fan": FeatureFanViewedArea}
"""Viewed-area model of each visual-SLAM sensor name."""
SENSORS = ("laser", *FEATURE_VIEWS)
VSLAM_RESOLUTION = 0.2  # label cells of a visual-SLAM map without map.yaml (the paper's)


@dataclass(frozen=True)
class MapLabeling:
    """A labeled map.

    Attributes
    ----------
    labels : (H, W) int
        Final label per cell indexing ``names`` (after the CRF when it ran, read by region
        with ``by_region``), -1 unviewed.
    accumulated_labels : (H, W) int
        Most probable accumulated label per cell, before the CRF, -1 unviewed.
    accumulation : Accumulation
        The accumulated evidence, held over the viewed cells' bounding box
        (:class:`pliss.maps.accumulate.Accumulation`).
    view_counts : (H, W) int
        Frames whose viewed area touched each cell.
    names : tuple of str
        Label names.
    geometry : GridGeometry
        The label grid: the map's, coarsened to ``resolution`` when given; without
        ``map.yaml``, a grid of 0.2 m cells fitted around the features and poses.
    energy_before, energy_after : float or None
        CRF energy of the accumulated labeling and of the CRF's; None without the CRF.
    n_frames : int
        Frames given.
    n_frames_without_view : int
        Frames that gave no viewed area (nothing in view), counted, not hidden.
    n_frames_without_pose : int
        Frames left out because the recording has no pose for them (``nan`` in
        ``poses.csv``, or a ``time_offset`` that takes them next to such a row), counted,
        not hidden.
    sensor : str
        ``"laser"``, ``"vslam"`` or ``"vslam-fan"``.
    backend : str or None
        Max-flow backend the CRF used.
    regions : (H, W) int or None
        The map's regions the labels were read by (:func:`pliss.maps.regions.map_regions`);
        None without ``by_region``.
    crf_cycles : int or None
        Passes of alpha-expansion over the labels until no move helped; None without the CRF.
    """

    labels: np.ndarray
    accumulated_labels: np.ndarray
    accumulation: Accumulation
    view_counts: np.ndarray
    names: tuple[str, ...]
    geometry: GridGeometry
    energy_before: float | None
    energy_after: float | None
    n_frames: int
    n_frames_without_view: int
    n_frames_without_pose: int
    sensor: str
    backend: str | None
    regions: np.ndarray | None = None
    crf_cycles: int | None = None

    @property
    def probabilities(self) -> np.ndarray:
        """``(H, W, L)`` float: normalised accumulated distributions, uniform where unviewed
        (made on each access, ``H W L`` floats: ``accumulation.probabilities(window)`` gives a
        part of a large map)."""
        return self.accumulation.probabilities()


def _camera_mount(sequence: Sequence) -> tuple[float, Mount]:
    camera = sequence.camera
    if camera is None:
        raise PlissInputError("sequence.json has no 'camera' block (hfov is needed)",
                              source=str(sequence.path))
    return camera.hfov, camera.mount


def label_map(
    sequence: Sequence,
    distributions: np.ndarray,
    names: tuple[str, ...] | list[str],
    *,
    frames: np.ndarray | None = None,
    sensor: str = "laser",
    crf: bool = True,
    smoothness: float = 1.0,
    adjacency: np.ndarray | None = None,
    unviewed: str = "exclude",
    backend: str = "auto",
    time_offset: float = 0.0,
    max_range: float = 6.0,
    smoothing: str = "median",
    max_height: float = 2.5,
    resolution: float | None = None,
    range_power: float = 0.0,
    by_region: bool = False,
    door_width: float = DEFAULT_DOOR_WIDTH,
) -> MapLabeling:
    """Label the Sequence's map from per-frame label distributions.

    Parameters
    ----------
    sequence : Sequence
        Needs ``poses.csv``, the ``camera`` block and ``map.yaml`` (laser) or
        ``features.npz`` (vslam: the grid is ``map.yaml``'s when there is one, walls unused;
        otherwise one around the features and poses, 0.2 m cells unless ``resolution``).
    distributions : (T, L) float
        Label distribution per frame, rows summing to 1.
    names : sequence of str
        ``L`` label names.
    frames : (T,) int, optional
        Sequence frame of each row (default ``0 .. T-1``).
    sensor : {"laser", "vslam", "vslam-fan"}
        Viewed-area model: laser ray-trace, visual-SLAM trapezium (the paper's), or a fan of
        wedges reaching the visible features (:class:`FeatureFanViewedArea`, not in the
        paper).
    crf : bool
        Run the CRF (alpha-expansion) after accumulation.
    smoothness : float
        Weight of the CRF's pairwise term.
    adjacency : (L, L) float, optional
        Label-adjacency costs (default Potts).
    unviewed : {"exclude", "uniform"}
        Unviewed cells left out, or joined with a uniform data term
        (:func:`pliss.maps.crf.build_energy`).
    backend : {"auto", "pymaxflow", "scipy"}
        Max-flow backend (see :mod:`pliss.maps.alpha_expansion`).
    time_offset : float
        Laser-camera time offset in seconds (see :func:`pliss.maps.poses.camera_poses`).
    max_range : float
        Viewed-area range, m (the visual-SLAM sensors' distance threshold too).
    smoothing : {"median", "mean", "none"}
        Laser scan smoothing over the 5° window
        (:class:`pliss.maps.viewed_laser.LaserViewedArea`).
    max_height : float
        Height threshold, m, of the features the visual-SLAM sensors (trapezium and fan) use
        (``max_range`` is their distance threshold).
    resolution : float, optional
        Label-grid cell side in metres, a whole multiple of the map's (e.g. 0.2 on a 0.05 m
        map, as the paper); default the map's own. Rays are still cast on the full map.
    range_power : float
        Weigh a viewed cell r metres from the camera by ``min(1, r^-range_power)``
        (:mod:`pliss.maps.accumulate`; 2: as the image share of what it sees falls); 0, the
        paper's, weighs every viewed cell alike.
    by_region : bool
        Read the labeled map by the map's regions (rooms split at door-wide openings): the
        cells of each take the label most of its viewed cells have (:mod:`pliss.maps.regions`,
        an extension; needs ``map.yaml``).
    door_width : float
        With ``by_region``, metres: an opening at most this wide separates two regions.

    Returns
    -------
    MapLabeling
    """
    check_choice(sensor, "sensor", SENSORS)
    if not isinstance(sequence, Sequence):
        raise PlissInputError(f"sequence: expected a pliss.io.Sequence (Sequence(path)), got "
                              f"{type(sequence).__name__}")
    if by_region:
        door_width = float(check_positive(door_width, "door_width"))
        if not sequence.has("map.yaml"):
            raise PlissInputError("by_region (--by-region): the map's regions come from its "
                                  "occupancy map, and the Sequence has no map.yaml",
                                  source=str(sequence.path))
    names = tuple(str(n) for n in names)
    if len(set(names)) != len(names):
        twice = sorted({n for n in names if names.count(n) > 1})
        raise PlissInputError(f"names: expected distinct label names, got {twice} twice")
    distributions = check_distributions(distributions)
    if distributions.shape[1] != len(names):
        raise PlissInputError(
            f"distributions: expected {len(names)} columns (one per name), got "
            f"{distributions.shape[1]}"
        )
    n = len(distributions)
    if frames is None:
        if n > sequence.n_frames:
            raise PlissInputError(f"distributions: expected at most one row per frame of the "
                                  f"Sequence ({sequence.n_frames}), got {n} (give frames to "
                                  "say which)")
        frames = np.arange(n)
    frames = check_array(frames, "frames", ndim=1, dtype=None, integral=True).astype(np.int64)
    check_positive(max_height, "max_height")
    time_offset = float(check_array(time_offset, "time_offset (seconds)", ndim=0))
    if len(frames) != n:
        raise PlissInputError(f"frames: expected {n} entries, got {len(frames)}")
    if n and (frames.min() < 0 or frames.max() >= sequence.n_frames):
        raise PlissInputError(
            f"frames: expected values in [0, {sequence.n_frames}), got [{frames.min()}, "
            f"{frames.max()}]"
        )
    hfov, mount = _camera_mount(sequence)
    poses_source = str(sequence.path / "poses.csv")
    cameras = camera_poses(sequence.times, sequence.poses, mount, time_offset=time_offset)[frames]
    # A recording keeps a frame it had no pose for (nan, as imported); it views nothing here.
    posed = np.isfinite(cameras).all(axis=1)
    if n and not posed.any():
        raise PlissInputError("no frame has a pose (x, y, yaw are nan in every row given)",
                              source=poses_source)
    frames, cameras, distributions = frames[posed], cameras[posed], distributions[posed]
    if sensor == "laser" or sequence.has("map.yaml"):
        grid = sequence.occupancy_map
        base = sequence.poses[frames]
        known = np.isfinite(base).all(axis=1)  # a frame moved onto a pose by time_offset
        check_inside(base[known], grid.geometry, source=poses_source, frames=frames[known])
        # The label grid; the CRF reads the walls on the map's own cells.
        factor = cell_factor(grid, resolution)
        geometry = coarsen_geometry(grid.geometry, factor)
    else:  # a visual-SLAM map alone: a grid around the features and the trajectory
        poses = sequence.poses[np.isfinite(sequence.poses).all(axis=1)]
        geometry = feature_geometry(sequence.features.points, poses,
                                    VSLAM_RESOLUTION if resolution is None else resolution)
    accumulator = GridAccumulator(geometry, n_labels=len(names), range_power=range_power)
    if sensor == "laser":
        viewer = LaserViewedArea(grid, hfov=hfov, max_range=max_range, smoothing=smoothing)
        polygons = (viewer.polygon(c) for c in cameras)
    else:
        features = sequence.features  # checked against the Sequence's frames when read
        viewer = FEATURE_VIEWS[sensor](hfov=hfov, max_distance=max_range, max_height=max_height)
        polygons = (
            viewer.polygon(c, features.points[features.visible(int(f))])
            for c, f in zip(cameras, frames, strict=True)
        )
    without_view = 0
    for polygon, distribution, camera in zip(polygons, distributions, cameras, strict=True):
        if polygon is None or accumulator.add(polygon, distribution, camera[:2]) == 0:
            without_view += 1
    accumulation = accumulator.result()
    accumulated = accumulation.labels()
    labels, before, after, used, cycles = accumulated, None, None, None, None
    if crf:
        walls = grid if sensor == "laser" else None  # walls on the map's own cells
        energy = build_energy(accumulation, walls, smoothness=smoothness, adjacency=adjacency,
                              unviewed=unviewed, crop=True)
        window = energy.window
        start = np.where(accumulated[window] >= 0, accumulated[window],
                         np.argmin(energy.unary, axis=-1))
        result = alpha_expansion(energy, labels=start, backend=backend)
        labels = np.full(accumulated.shape, -1)  # cells outside the window are inactive
        labels[window] = result.labels
        used, before, after = result.backend, result.initial_energy, result.energy
        cycles = result.n_cycles
    regions = None
    if by_region:
        regions = _regions_on(grid, factor, door_width)
        labels = label_by_region(labels, regions, accumulation.viewed)
    return MapLabeling(
        labels=labels, accumulated_labels=accumulated, accumulation=accumulation,
        view_counts=accumulation.on_grid(accumulation.view_counts, 0), names=names,
        geometry=geometry,
        energy_before=before, energy_after=after, n_frames=n, n_frames_without_view=without_view,
        n_frames_without_pose=int(n - posed.sum()), sensor=sensor, backend=used,
        regions=regions, crf_cycles=cycles,
    )


def _regions_on(grid, factor: int, door_width: float) -> np.ndarray:
    """The map's regions found on its own cells, read on the label grid of ``factor`` times
    larger cells (:func:`pliss.maps.grid.coarsen_geometry`): each label cell the region of
    its block's centre cell."""
    regions = map_regions(grid, door_width=door_width)
    if factor == 1:
        return regions
    h, w = regions.shape
    rows = np.minimum(np.arange(-(-h // factor)) * factor + factor // 2, h - 1)
    cols = np.minimum(np.arange(-(-w // factor)) * factor + factor // 2, w - 1)
    return regions[np.ix_(rows, cols)]


def grid_accuracy(
    labels: np.ndarray, names, truth: LabelGrid, *, mask=None, geometry: GridGeometry | None = None
) -> float:
    """Share of cells whose label name equals the ground truth's.

    Counted over cells that have a ground-truth room (``truth.labels >= 0``) and a label
    (``labels >= 0``), further restricted by ``mask`` ``(H, W)`` bool when given (the paper
    counts only viewed cells). NaN when no cell counts; names none of which is a category of
    ``truth`` are refused (their map would score 0). A coarser label grid (whole multiples
    of the truth's cells, same origin) is compared cell by cell on the truth's grid. With
    ``geometry`` (the labels' grid) the truth's origin and resolution are checked against it.

    Parameters
    ----------
    labels : (H, W) int
        Label index per cell into ``names``, -1 where none.
    names : sequence of str
        The labels' names, compared with ``truth.names``.
    truth : LabelGrid
        The Sequence's label grid.
    mask : (H, W) bool, optional
        Cells to count (e.g. the viewed ones).
    geometry : GridGeometry, optional
        The labels' grid, checked against the truth's.

    Returns
    -------
    float
        The share in [0, 1], or NaN.
    """
    labels = np.asarray(labels)
    if geometry is not None:
        ratio = geometry.resolution / truth.geometry.resolution
        if (np.abs(np.subtract(geometry.origin, truth.geometry.origin)).max() > 1e-6
                or abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1):
            raise PlissInputError(
                f"label_grid.npz: resolution {truth.geometry.resolution} m and origin "
                f"{truth.geometry.origin} do not match the map's grid (resolution "
                f"{geometry.resolution} m, origin {geometry.origin})"
            )
    big, small = truth.labels.shape, labels.shape
    if labels.ndim == 2 and small != big:  # a coarser label grid: find its cell factor
        # The grids' ratio when known; by shape alone two factors can fit a small grid.
        factors = (range(2, big[0] + 1) if geometry is None
                   else [round(geometry.resolution / truth.geometry.resolution)])
        for factor in factors:
            if small == (-(-big[0] // factor), -(-big[1] // factor)):
                labels = refine_labels(labels, factor, big)
                mask = None if mask is None else refine_labels(mask, factor, big)
                break
    if truth.labels.shape != labels.shape:
        raise PlissInputError(
            f"label_grid.npz: expected the map's shape {labels.shape} (or a whole multiple of "
            f"it), got {truth.labels.shape}"
        )
    names = [str(n) for n in names]
    if names and not set(names) & set(truth.names):  # every cell would read wrong: 0 %
        raise PlissInputError(f"names: none of {names[:5]} is a category of the label grid "
                              f"({list(truth.names)}); discovered labels need matching to the "
                              "rooms first (pliss eval)")
    lookup = np.array([truth.names.index(n) if n in truth.names else -2 for n in names] + [-3])
    predicted = lookup[np.where(labels >= 0, labels, len(names))]
    counted = (truth.labels >= 0) & (labels >= 0)
    if mask is not None:
        counted &= np.asarray(mask, bool)
    if not counted.any():
        return float("nan")
    return float((predicted[counted] == truth.labels[counted]).mean())
