"""Rendering speed: frames per second of simworld.render on a furnished 10-room home.

For each backend (OSMesa, EGL) and resolution (320x240, 640x480) a child process (PyOpenGL
binds one platform per process) builds a procedural 10-room furnished home, and renders the
poses of a tour through it:

* ``full``: a complete frame, colour + depth + semantic passes (what ``simworld generate``
  writes per frame, PNG encoding excluded);
* ``full/CPU-s``: full frames per CPU second summed over all threads (Mesa's llvmpipe
  rasterises on several), which does not depend on how busy the machine is;
* ``colour``: the colour pass alone;
* reference, measured in the same child: pyrender's own default path on the raw primitive
  scene, one textured box room lit by a point light (pyrender's PBR shader), which is the
  "textured room" figure the rendering issue quotes (12-16 frames/s OSMesa, 54-84 EGL).

Targets: >= 60 frames/s with EGL and >= 15 with OSMesa at 320x240 (full frames).

Usage: ``python benchmarks/render.py [--quick] [--frames N]``.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

from pliss.cli.types import positive_int

TARGETS = {("egl", 320, 240): 60.0, ("osmesa", 320, 240): 15.0}


def _reference_fps(pyrender, width: int, height: int, n: int) -> float:
    import numpy as np
    import trimesh

    from simworld.render.textures import TextureSpec, make_texture

    room = trimesh.creation.box((4.0, 3.0, 2.5))
    room.invert()  # seen from inside
    room.apply_translation((2.0, 1.5, 1.25))
    room.unmerge_vertices()
    uv = room.vertices[:, :2] / 1.5
    texture = pyrender.Texture(source=make_texture(TextureSpec("tiles", (0.9, 0.9, 0.9)), 0),
                               source_channels="RGB")
    material = pyrender.MetallicRoughnessMaterial(baseColorTexture=texture)
    primitive = pyrender.Primitive(positions=room.vertices.astype(np.float32),
                                   normals=room.vertex_normals.astype(np.float32),
                                   texcoord_0=uv.astype(np.float32),
                                   indices=room.faces.astype(np.uint32), material=material)
    scene = pyrender.Scene(ambient_light=(0.3, 0.3, 0.3))
    scene.add(pyrender.Mesh([primitive]))
    scene.add(pyrender.PointLight(intensity=10.0), pose=_translation(2.0, 1.5, 2.3))
    camera = scene.add(pyrender.PerspectiveCamera(yfov=0.9, aspectRatio=width / height),
                       pose=np.eye(4))
    renderer = pyrender.OffscreenRenderer(width, height)
    poses = []
    for k in range(n):
        pose = _translation(2.0, 1.5, 1.2)
        yaw = 0.3 * k
        pose[:3, :3] = [[np.cos(yaw), 0, np.sin(yaw)], [np.sin(yaw), 0, -np.cos(yaw)], [0, 1, 0]]
        poses.append(pose)
    renderer.render(scene)
    start = time.perf_counter()
    for pose in poses:
        scene.set_pose(camera, pose)
        renderer.render(scene)
    elapsed = time.perf_counter() - start
    renderer.delete()
    return n / elapsed


def _translation(x, y, z):
    import numpy as np

    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def worker(backend: str, width: int, height: int, n_frames: int, n_rooms: int) -> dict:
    """Run in a child process: time one backend at one resolution."""
    from pliss.io.sequence import CameraInfo, Mount
    from simworld.generate import generate_home
    from simworld.render import HomeRenderer
    from simworld.trajectory import make_trajectory

    home = generate_home(n_rooms, rng=0)
    poses = make_trajectory(home, n_frames, rng=0).poses
    camera = CameraInfo(width=width, height=height, hfov=1.1345, mount=Mount(z=1.2))
    start = time.perf_counter()
    renderer = HomeRenderer(home, camera, backend=backend, rng=0)
    build = time.perf_counter() - start
    renderer.render(poses[0])  # first frame uploads the scene
    start, cpu = time.perf_counter(), time.process_time()
    for k, pose in enumerate(poses):
        renderer.render(pose, frame=k)
    full = n_frames / (time.perf_counter() - start)
    full_cpu = n_frames / (time.process_time() - cpu)  # all threads: independent of load
    renderer.render_color(poses[0])  # its own first call builds the colour-only pass
    start = time.perf_counter()
    for pose in poses:
        renderer.render_color(pose)
    colour = n_frames / (time.perf_counter() - start)
    renderer.close()
    reference = _reference_fps(renderer._pyrender, width, height, n_frames)
    return {"backend": renderer.backend, "width": width, "height": height, "full": full,
            "full_cpu": full_cpu,
            "colour": colour, "reference": reference, "build_s": build,
            "furniture": len(home.furniture), "rooms": len(home.rooms)}


def run_child(backend, width, height, n_frames, n_rooms) -> dict:
    out = subprocess.run(
        [sys.executable, __file__, "--worker", backend, str(width), str(height),
         str(n_frames), str(n_rooms)], capture_output=True, text=True, timeout=900)
    if out.returncode != 0:
        return {"backend": backend, "width": width, "height": height,
                "error": (out.stderr.strip().splitlines() or ["failed"])[-1]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny run (80x60, 5 frames)")
    parser.add_argument("--frames", type=positive_int, default=200)
    parser.add_argument("--backends", nargs="+", default=["osmesa", "egl"],
                        choices=["osmesa", "egl"], help="backends to time")
    parser.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        backend, width, height, n_frames, n_rooms = args.worker
        print(json.dumps(worker(backend, int(width), int(height), int(n_frames), int(n_rooms))))
        return 0
    if args.quick:
        runs = [("auto", 80, 60)]
        n_frames, n_rooms = 5, 4
    else:
        runs = [(b, w, h) for b in args.backends for w, h in ((320, 240), (640, 480))]
        n_frames, n_rooms = args.frames, 10
    print(f"simworld.render: frames/s on a furnished {n_rooms}-room home, {n_frames} poses of a "
          "tour; reference = pyrender's lit PBR path on one textured box room")
    header = (f"{'backend':8} {'size':>8} {'full':>8} {'full/CPU-s':>10} {'colour':>8} "
              f"{'reference':>10} {'ratio':>6} {'target':>9}")
    print(header)
    print("-" * len(header))
    failed = False
    for backend, width, height in runs:
        row = run_child(backend, width, height, n_frames, n_rooms)
        size = f"{width}x{height}"
        if "error" in row:
            # A machine without a GL backend is reported; any other failure fails the run.
            print(f"{backend:8} {size:>8} unavailable: {row['error']}")
            failed = failed or "BackendUnavailableError" not in row["error"]
            continue
        target = TARGETS.get((row["backend"], width, height))
        verdict = "" if target is None else (f"{target:.0f} " + ("ok" if row["full"] >= target
                                                                 else "MISSED"))
        print(f"{row['backend']:8} {size:>8} {row['full']:8.1f} {row['full_cpu']:10.1f} "
              f"{row['colour']:8.1f} {row['reference']:10.1f} "
              f"{row['full'] / row['reference']:6.2f} {verdict:>9}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
