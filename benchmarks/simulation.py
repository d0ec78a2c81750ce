"""simworld speed: a whole image-less Sequence, and the laser, against references in the same run.

1. Sequence: a 10-room procedural home, a 1,000-frame tour, and the image-less Sequence
   (poses, labels, 360-beam scans, exact and scan-built maps, label grid, rooms, sparse
   features with visibility), written to a temporary folder. Reference: writing the same
   arrays with NumPy alone (``np.savez_compressed`` of scans, poses and the feature map), the
   disk-and-compression floor no Sequence writer can go below. Target: <= 10 s.
2. Laser: 360-beam scans per second in that home along the tour, :func:`simworld.laser.cast_rays`
   (as :func:`simworld.laser.simulate_scans` calls it, back faces skipped) against two
   references on the same poses and segments: dense vectorised NumPy (every beam against every
   segment) and trimesh's ray-mesh intersection on the walls and furniture extruded to a mesh
   (a peer library). The ranges must agree. Target: >= 1,000 scans/s.

Usage: ``python benchmarks/simulation.py [--quick]`` (``--quick``: a 4-room home, 60 frames).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

# Run as a script, this file's folder comes first on sys.path and its name would hide the
# simworld package: look the package up from the installed project instead.
if sys.path and Path(sys.path[0]).resolve() == Path(__file__).resolve().parent:
    sys.path.pop(0)


def dense_rays(origins, headings, segments, angles, chunk: int = 8) -> np.ndarray:
    """Every beam against every segment, vectorised: the plain NumPy reference."""
    out = np.empty((len(origins), len(angles)))
    a0, e = segments[:, 0], segments[:, 1] - segments[:, 0]
    for c in range(0, len(origins), chunk):
        theta = headings[c : c + chunk, None] + angles[None]
        dx, dy = np.cos(theta)[..., None], np.sin(theta)[..., None]
        rel = a0[None] - origins[c : c + chunk, None]
        rx, ry = rel[..., 0][:, None], rel[..., 1][:, None]
        den = dx * e[:, 1] - dy * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            r = (rx * e[:, 1] - ry * e[:, 0]) / den
            v = (rx * dy - ry * dx) / den
        r = np.where((den != 0) & (r > 0) & (v >= 0) & (v <= 1), r, np.inf)
        out[c : c + chunk] = r.min(axis=-1)
    return out


def trimesh_rays(origins, headings, segments, angles, z: float = 0.3):
    """Extrude each segment to a vertical quad and cast with trimesh (a peer library)."""
    import trimesh

    n = len(segments)
    lo, hi = np.full((n, 1), z - 1.0), np.full((n, 1), z + 1.0)
    v = np.concatenate([np.hstack([segments[:, 0], lo]), np.hstack([segments[:, 1], lo]),
                        np.hstack([segments[:, 1], hi]), np.hstack([segments[:, 0], hi])])
    k = np.arange(n)
    faces = np.concatenate([np.stack([k, k + n, k + 2 * n], 1),
                            np.stack([k, k + 2 * n, k + 3 * n], 1)])
    mesh = trimesh.Trimesh(v, faces, process=False)
    theta = (headings[:, None] + angles[None]).ravel()
    dirs = np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], 1)
    starts = np.repeat(np.hstack([origins, np.full((len(origins), 1), z)]), len(angles), 0)
    locations, index_ray, _ = mesh.ray.intersects_location(starts, dirs, multiple_hits=True)
    out = np.full(len(theta), np.inf)
    dist = np.linalg.norm(locations - starts[index_ray], axis=1)
    np.minimum.at(out, index_ray, dist)
    return out.reshape(len(origins), len(angles))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny input, for CI smoke runs")
    args = parser.parse_args()
    from pliss.io import SequenceWriter
    from simworld.generate import generate_home
    from simworld.laser import LaserModel, cast_rays
    from simworld.sequence_writer import write_sequence
    from simworld.trajectory import make_trajectory

    n_rooms, n_frames, n_peer = (4, 60, 10) if args.quick else (10, 1000, 100)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        home = generate_home(n_rooms, rng=0)
        run = make_trajectory(home, n_frames, rng=0)
        write_sequence(home, run, Path(tmp) / "seq", rng=0)
        total = time.perf_counter() - start
        from pliss.io import Sequence

        seq = Sequence(Path(tmp) / "seq")
        scans, fmap = seq.scans, seq.features
        start = time.perf_counter()
        with SequenceWriter(Path(tmp) / "floor", n_frames=n_frames, frame_rate=10.0) as w:
            np.savez_compressed(w.tmp / "scans.npz", ranges=scans)
            np.savez_compressed(w.tmp / "poses.npz", poses=run.poses, times=run.times)
            np.savez_compressed(w.tmp / "features.npz", points=fmap.points,
                                visible_indptr=fmap.visible_indptr,
                                visible_indices=fmap.visible_indices)
        floor = time.perf_counter() - start
    model = LaserModel()
    segments, glass, closed = home.sided_obstacle_segments(model.mount.z)
    segments, closed = segments[~glass], closed[~glass]
    poses = run.poses
    kwargs = dict(angle_min=model.angle_min, angle_increment=model.angle_increment,
                  n_beams=model.n_beams, range_max=np.inf, closed=closed)
    cast_rays(poses[:10, :2], poses[:10, 2], segments, **kwargs)  # warm up
    start = time.perf_counter()
    ours = cast_rays(poses[:, :2], poses[:, 2], segments, **kwargs)
    t_ours = time.perf_counter() - start
    start = time.perf_counter()
    dense = dense_rays(poses[:, :2], poses[:, 2], segments, model.angles)
    t_dense = time.perf_counter() - start
    start = time.perf_counter()
    peer = trimesh_rays(poses[:n_peer, :2], poses[:n_peer, 2], segments, model.angles)
    t_peer = time.perf_counter() - start
    agree_dense = float(np.nanmax(np.abs(np.where(np.isinf(ours), 0, ours - dense))))
    both = np.isfinite(ours[:n_peer]) & np.isfinite(peer)
    agree_peer = float(np.abs(ours[:n_peer][both] - peer[both]).max()) if both.any() else 0.0
    same_inf = bool((np.isinf(ours) == np.isinf(dense)).all())

    print(f"simworld benchmark: {n_rooms}-room home, {len(home.walls)} walls, "
          f"{len(home.furniture)} furniture, {len(segments)} laser segments, {n_frames} frames")
    print()
    print("| figure | value | reference | reference value | ratio | target |")
    print("|---|---|---|---|---|---|")
    print(f"| image-less Sequence, {n_frames} frames | {total:.2f} s | NumPy savez of scans, "
          f"poses, features | {floor:.2f} s | {total / floor:.1f} | <= 10 s: "
          f"{'met' if total <= 10 else 'NOT met'} |")
    rate, rate_dense, rate_peer = n_frames / t_ours, n_frames / t_dense, n_peer / t_peer
    print(f"| laser, 360 beams | {rate:.0f} scans/s | dense NumPy (all beams x all segments) | "
          f"{rate_dense:.0f} scans/s | {rate / rate_dense:.1f} | >= 1000 scans/s: "
          f"{'met' if rate >= 1000 else 'NOT met'} |")
    print(f"| laser, 360 beams | {rate:.0f} scans/s | trimesh ray-mesh ({n_peer} scans) | "
          f"{rate_peer:.0f} scans/s | {rate / rate_peer:.1f} | |")
    print()
    print(f"max |ours - dense| = {agree_dense:.2e} m, same no-return beams: {same_inf}; "
          f"max |ours - trimesh| = {agree_peer:.2e} m")
    if agree_dense > 1e-9 or not same_inf or agree_peer > 1e-6:
        raise SystemExit("DIFFERENT ranges from the references")


if __name__ == "__main__":
    main()
