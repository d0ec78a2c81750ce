"""Map labeling speed: accumulation per frame and the CRF, against the references.

1. Accumulation, 20 cm grid, 6 m range: ms per frame to add one frame's distribution over its
   laser viewed-area polygon (exact coverage + sums), beside the same with shapely's
   vectorised box-polygon intersection (the library primitive for exact coverage), and the
   polygon itself (ray trace of the occupancy grid within a 65° field of view, smoothing).
2. CRF: alpha-expansion on 150x125 with 3 labels and 500x500 with 8 labels, beside
   PyMaxflow's ``aexpansion_grid`` on the same energy (uniform edge weights, since
   ``aexpansion_grid`` has no per-edge weights), with the energies reached; then ours with
   per-edge wall weights, and the BSD SciPy backend.
3. A map in a large grid of unknown space (a gmapping grid of 4,000 x 4,000 cells at 5 cm
   around a 25 x 30 m floor): accumulation and CRF (``build_energy(crop=True)`` and
   alpha-expansion, 8 labels) on it, beside the same frames on the floor's own grid: seconds
   and peak traced memory, and what sums over the whole grid would hold.

Energies come from a synthetic floor plan: Voronoi rooms of random labels, data terms
``-log p`` of noisy per-cell distributions (a third of the cells misleading), Potts costs.
Usage: ``python benchmarks/maps.py [--quick]``.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from pliss.io.mapserver import OccupancyMap
from pliss.maps.accumulate import GridAccumulator
from pliss.maps.alpha_expansion import alpha_expansion
from pliss.maps.coverage import polygon_coverage_shapely
from pliss.maps.crf import GridEnergy, build_energy, potts
from pliss.maps.viewed_laser import LaserViewedArea


def best_of(function, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        times.append(time.perf_counter() - start)
    return min(times), value


def floor_plan(shape, n_rooms, rng):
    """Voronoi rooms ``(H, W)`` int and a wall mask on their boundaries."""
    h, w = shape
    seeds = rng.uniform([0, 0], [h, w], (n_rooms, 2))
    ii, jj = np.mgrid[0:h, 0:w]
    rooms = np.argmin((ii[..., None] - seeds[:, 0]) ** 2 + (jj[..., None] - seeds[:, 1]) ** 2, -1)
    walls = np.zeros(shape, bool)
    walls[:, 1:] |= rooms[:, 1:] != rooms[:, :-1]
    walls[1:, :] |= rooms[1:, :] != rooms[:-1, :]
    doors = rng.random(shape) < 0.15  # gaps in the walls
    return rooms, walls & ~doors


def accumulation_rows(n_frames, rng, *, open_space):
    shape = (125, 150)  # 25 m x 30 m at 20 cm
    _, walls = floor_plan(shape, 12, rng)
    if open_space:  # nothing stops the view short of 6 m: the largest polygons
        walls = np.zeros(shape, bool)
    grid = OccupancyMap(walls.astype(float), 0.2, (0.0, 0.0, 0.0))
    viewer = LaserViewedArea(grid, hfov=np.deg2rad(65), max_range=6.0)
    free = np.argwhere(~walls)
    picks = free[rng.integers(0, len(free), n_frames)]
    cameras = np.c_[(picks[:, 1] + 0.5) * 0.2, (picks[:, 0] + 0.5) * 0.2,
                    rng.uniform(-np.pi, np.pi, n_frames)]
    distributions = rng.dirichlet(np.ones(4), n_frames)
    polygon_time, polygons = best_of(lambda: [viewer.polygon(c) for c in cameras], 3)
    polygons = [p for p in polygons if p is not None]

    def ours(range_power=0.0):
        accumulator = GridAccumulator(grid.geometry, n_labels=4, range_power=range_power)
        for polygon, d in zip(polygons, distributions, strict=False):
            accumulator.add(polygon, d, polygon[0])  # a laser polygon starts at the camera
        return accumulator.result()

    def reference(range_power=0.0):
        totals = np.zeros((*shape, 4))
        for polygon, d in zip(polygons, distributions, strict=False):
            cover = polygon_coverage_shapely(polygon, grid.geometry)
            ranges = np.hypot((cover.cols + 0.5) * 0.2 - polygon[0, 0],
                              (cover.rows + 0.5) * 0.2 - polygon[0, 1])
            weights = cover.fractions * np.maximum(ranges, 1.0) ** -range_power
            totals[cover.rows, cover.cols] += weights[:, None] * d
        return totals

    ours_time, result = best_of(ours, 3)
    weighed_time, weighed = best_of(lambda: ours(2.0), 3)
    reference_time, totals = best_of(reference, 1)
    assert np.allclose(result.on_grid(result.totals, 0.0), totals, atol=1e-9)
    assert np.allclose(weighed.on_grid(weighed.totals, 0.0), reference(2.0), atol=1e-9)
    n = len(polygons)
    mean_cells = result.view_counts.sum() / n
    place = "open space" if open_space else "floor plan"
    return [
        f"| {place}, {mean_cells:.0f} cells per frame | accumulation (exact coverage + sums) | "
        f"{1e3 * ours_time / n:.3f} | {1e3 * reference_time / n:.3f} | "
        f"{ours_time / reference_time:.3f} |",
        f"| {place} | the same with `range_power` 2 (range weights) | "
        f"{1e3 * weighed_time / n:.3f} | {1e3 * reference_time / n:.3f} | "
        f"{weighed_time / reference_time:.3f} |",
        f"| {place} | viewed-area polygon (ray trace + smoothing) | "
        f"{1e3 * polygon_time / n:.3f} | - | - |",
    ]


def accumulation_table(n_frames, rng):
    print(f"## Accumulation (grid 125x150 at 20 cm, 6 m range, 65° FOV, {n_frames} frames)")
    print("| map | step | ms per frame | reference (shapely box intersection) ms | ratio |")
    print("|---|---|---|---|---|")
    for open_space in (False, True):
        for row in accumulation_rows(n_frames, rng, open_space=open_space):
            print(row)
    print()


def crf_energy(shape, n_labels, rng, *, walls):
    rooms, wall_mask = floor_plan(shape, max(4, shape[0] * shape[1] // 8000), rng)
    truth = rng.integers(0, n_labels, rooms.max() + 1)[rooms]
    p = rng.dirichlet(np.ones(n_labels), shape)
    honest = rng.random(shape) > 1 / 3
    p[honest] = 0.5 * p[honest] + 0.5 * np.eye(n_labels)[truth[honest]]
    unary = -np.log(np.maximum(p, 1e-6))
    h, w = shape
    right, down = np.ones((h, w - 1)), np.ones((h - 1, w))
    if walls:
        open_cell = (~wall_mask).astype(float)
        right, down = open_cell[:, :-1] * open_cell[:, 1:], open_cell[:-1] * open_cell[1:]
    return GridEnergy(unary, 1.5 * potts(n_labels), right, down, np.ones(shape, bool))


def crf_table(cases, rng, *, repeats):
    import maxflow

    print(f"## CRF by alpha-expansion (Potts x 1.5; PyMaxflow times best of {repeats})")
    print("| grid | labels | aexpansion_grid s | its energy | ours s (same energy) | ours energy "
          "| ratio | ours s with per-edge walls | ratio | SciPy backend s (same energy) "
          "| SciPy energy |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for shape, n_labels in cases:
        seed = int(rng.integers(1 << 30))
        energy = crf_energy(shape, n_labels, np.random.default_rng(seed), walls=False)
        walled = crf_energy(shape, n_labels, np.random.default_rng(seed), walls=True)
        ref_time, ref_labels = best_of(
            lambda e=energy: maxflow.aexpansion_grid(e.unary, e.label_cost), repeats)
        ours_time, ours = best_of(
            lambda e=energy: alpha_expansion(e, backend="pymaxflow"), repeats)
        wall_time, _ = best_of(lambda e=walled: alpha_expansion(e, backend="pymaxflow"), repeats)
        scipy_time, fallback = best_of(lambda e=energy: alpha_expansion(e, backend="scipy"), 1)
        scipy_cells = f"{scipy_time:.3f}", f"{fallback.energy:.1f}"
        print(f"| {shape[0]}x{shape[1]} | {n_labels} | {ref_time:.3f} | "
              f"{energy.energy(ref_labels):.1f} | {ours_time:.3f} | {ours.energy:.1f} | "
              f"{ours_time / ref_time:.2f} | {wall_time:.3f} | {wall_time / ref_time:.2f} | "
              f"{scipy_cells[0]} | "
              f"{scipy_cells[1]} |")
    print()


def padded_rows(floor_shape, grid_shape, n_frames, rng):
    """Accumulation and CRF on the floor's grid and on it padded into ``grid_shape``."""
    n_labels, res = 8, 0.05
    rooms, walls = floor_plan(floor_shape, 12, rng)
    walls[[0, -1], :] = walls[:, [0, -1]] = True  # views end on the floor's own grid
    floor = OccupancyMap(np.where(walls, 1.0, 0.0), res, (0.0, 0.0, 0.0))
    viewer = LaserViewedArea(floor, hfov=np.deg2rad(65), max_range=6.0)
    free = np.argwhere(~walls)
    picks = free[rng.integers(0, len(free), n_frames)]
    cameras = np.c_[(picks[:, 1] + 0.5) * res, (picks[:, 0] + 0.5) * res,
                    rng.uniform(-np.pi, np.pi, n_frames)]
    polygons = [viewer.polygon(c) for c in cameras]
    truth = rng.integers(0, n_labels, rooms.max() + 1)[rooms[picks[:, 0], picks[:, 1]]]
    distributions = 0.5 * np.eye(n_labels)[truth] + 0.5 * rng.dirichlet(np.ones(n_labels),
                                                                          n_frames)
    pad = ((grid_shape[0] - floor_shape[0]) // 2, (grid_shape[1] - floor_shape[1]) // 2)
    padded = OccupancyMap(np.pad(floor.occupancy, ((pad[0], grid_shape[0] - floor_shape[0]
                                                   - pad[0]), (pad[1], grid_shape[1]
                                                               - floor_shape[1] - pad[1])),
                                 constant_values=-1.0), res,
                          (-pad[1] * res, -pad[0] * res, 0.0))  # the floor where it was

    def label(grid):
        tracemalloc.start()
        start = time.perf_counter()
        accumulator = GridAccumulator(grid.geometry, n_labels=n_labels)
        for polygon, distribution in zip(polygons, distributions, strict=True):
            if polygon is not None:
                accumulator.add(polygon, distribution)
        result = alpha_expansion(build_energy(accumulator.result(), grid, crop=True))
        seconds = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return seconds, peak, result.energy

    own_s, own_peak, own_energy = label(floor)
    big_s, big_peak, big_energy = label(padded)
    whole = grid_shape[0] * grid_shape[1] * (n_labels + 2) * 8
    h, w = grid_shape
    return [f"| {floor_shape[0]}x{floor_shape[1]} floor in {h}x{w} unknown | {n_frames} | "
            f"{big_s:.2f} | {big_peak / 1e6:.0f} | {own_s:.2f} | {own_peak / 1e6:.0f} | "
            f"{big_s / own_s:.2f} | {big_peak / own_peak:.2f} | {whole / 1e6:.0f} | "
            f"{'yes' if abs(big_energy - own_energy) <= 1e-9 * abs(own_energy) else 'NO'} |"]


def padded_table(floor_shape, grid_shape, n_frames, rng):
    print("## A map in a large grid of unknown space (5 cm cells, 8 labels, accumulation + CRF)")
    print("| map | frames | padded s | padded peak MB | own grid s | own grid peak MB | "
          "ratio s | ratio MB | whole-grid sums would hold MB | same CRF energy |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for row in padded_rows(floor_shape, grid_shape, n_frames, rng):
        print(row)
    print()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny inputs (smoke test)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    accumulation_table(20 if args.quick else 500, rng)
    cases = [((30, 25), 3), ((40, 40), 4)] if args.quick else [((150, 125), 3), ((500, 500), 8)]
    crf_table(cases, rng, repeats=1 if args.quick else 3)
    if args.quick:
        padded_table((100, 120), (600, 600), 20, rng)
    else:
        padded_table((500, 600), (4000, 4000), 300, rng)


if __name__ == "__main__":
    main()
