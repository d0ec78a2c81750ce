"""A contact sheet: rendered frames arranged by room category, one row per category.

Each example is a view into one room of one home (procedural homes from consecutive seeds,
plus the shipped scenes, which bring labs, printer rooms and glass meeting rooms): the camera
stands just inside one of the room's doors and looks at the room's centre, as a robot entering
it would. ``simworld contact-sheet --out docs/contact-sheet.png`` writes the sheet in the docs.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import cv2
import numpy as np

from pliss.cli.types import integer_at_least, non_negative_int, number_in, positive_int
from pliss.errors import PlissInputError
from pliss.io.atomic import atomic_path, check_output_file
from pliss.io.image_file import write_image_file
from pliss.io.sequence import Mount
from pliss.validation import as_generator, check_positive


def room_viewpoint(home, room_id: int, rng: np.random.Generator) -> np.ndarray:
    """A robot pose ``[x, y, yaw]`` just inside a door of ``room_id``, facing the room's centre."""
    room = home.rooms[room_id]
    centre = np.array(room.shape.representative_point().coords[0])
    if room.shape.contains(room.shape.centroid):
        centre = room.centroid
    doors = [d for d in home.doors if room_id in d.rooms]
    if doors:
        door = doors[int(rng.integers(len(doors)))]
        inward = door.normal if door.rooms[1] == room_id else -door.normal
        position = door.position + 0.35 * inward
    else:  # a room without doors: from its farthest corner
        corners = room.polygon
        corner = corners[np.argmax(np.linalg.norm(corners - centre, axis=1))]
        position = corner + 0.6 * (centre - corner) / np.linalg.norm(centre - corner)
    yaw = float(np.arctan2(*(centre - position)[::-1]))
    return np.array([*position, yaw])


MAX_HOMES = 50
"""Procedural homes a sheet draws from (each is generated; a few give every category)."""
MAX_SHEET_PIXELS = 10**8
"""Largest contact sheet drawn (300 MB of RGB)."""


def collect_views(homes, per_category: int, rng) -> dict[str, list[tuple[object, int]]]:
    """Up to ``per_category`` (home, room id) pairs per category, from as many homes as possible."""
    views: dict[str, list[tuple[object, int]]] = {}
    taken = set()
    # First one room per category per home (variety across homes), then fill from the rest.
    for one_per_home in (True, False):
        for home in homes:
            seen = set()
            for room in home.rooms:
                full = len(views.get(room.category, [])) >= per_category
                if full or (id(home), room.id) in taken:
                    continue
                if one_per_home and room.category in seen:
                    continue
                seen.add(room.category)
                taken.add((id(home), room.id))
                views.setdefault(room.category, []).append((home, room.id))
    return views


def contact_sheet(homes, *, per_category: int = 5, width: int = 200, height: int = 150,
                  fov: float = 75.0, backend: str = "auto", preset: str = "easy",
                  rng=None) -> np.ndarray:
    """Render a contact sheet.

    Parameters
    ----------
    homes : sequence of simworld.home.Home
    per_category : int
        Examples per row.
    width, height : int
        Pixels per frame.
    fov : float
        Horizontal field of view, degrees.
    backend, preset
        As for :class:`simworld.render.renderer.HomeRenderer`.
    rng : int or numpy.random.Generator, optional

    Returns
    -------
    (rows * (height + 22), per_category * width, 3) uint8
        RGB; each row starts with a caption band naming its category.
    """
    # The renderer on first use: the command's parser (simworld --help) needs none of it.
    from simworld.render.camera import camera_from_degrees
    from simworld.render.renderer import HomeRenderer

    per_category = int(check_positive(per_category, "per_category", integer=True))
    rng = as_generator(rng)
    camera = camera_from_degrees(width, height, fov, mount=Mount(z=1.3, pitch=0.12))
    views = collect_views(homes, per_category, rng)
    pixels = len(views) * (height + 22) * per_category * width
    if pixels > MAX_SHEET_PIXELS:
        raise PlissInputError(
            f"per_category, width, height (--per-category, --width, --height): a sheet of "
            f"{len(views)} rows of {per_category} "
            f"tiles of {width}x{height} px holds {pixels:,} pixels; expected at most "
            f"{MAX_SHEET_PIXELS:,}")
    renderers: dict[int, HomeRenderer] = {}
    rows = []
    try:
        for category in sorted(views):
            tiles = []
            for home, room_id in views[category]:
                key = id(home)
                if key not in renderers:
                    renderers[key] = HomeRenderer(home, camera, backend=backend, preset=preset,
                                                  rng=int(rng.integers(2**31)))
                pose = room_viewpoint(home, room_id, rng)
                tiles.append(renderers[key].render_color(pose))
            tiles += [np.full((height, width, 3), 255, np.uint8)] * (per_category - len(tiles))
            caption = np.full((22, per_category * width, 3), 255, np.uint8)
            cv2.putText(caption, category.replace("_", " "), (6, 16), cv2.FONT_HERSHEY_SIMPLEX,
                        0.5, (0, 0, 0), 1, cv2.LINE_AA)
            rows.append(np.concatenate([caption, np.concatenate(tiles, axis=1)], axis=0))
    finally:
        for renderer in renderers.values():
            renderer.close()
    return np.concatenate(rows, axis=0)


def default_homes(n_homes: int, seed: int = 0) -> list:
    """Procedural homes of 8 to 10 rooms from ``seed``, plus every shipped scene."""
    from simworld.generate import generate_home
    from simworld.scene import list_scenes, load_scene

    homes = [generate_home(8 + k % 3, rng=seed + k) for k in range(n_homes)]
    return homes + [load_scene(name) for name in list_scenes()]


def add_contact_sheet_command(subparsers) -> None:
    """Register ``simworld contact-sheet`` on the ``simworld`` command's subparsers."""
    sheet = subparsers.add_parser("contact-sheet", help="render frames by room category as a PNG")
    sheet.add_argument("--out", help="PNG path (default: docs/contact-sheet.png, with "
                       "--preset hard docs/contact-sheet-hard.png)")
    sheet.add_argument("--homes", type=integer_at_least(1, MAX_HOMES), default=6,
                       help=f"procedural homes to draw from (at most {MAX_HOMES})")
    sheet.add_argument("--per-category", type=positive_int, default=5,
                       help="frames per category")
    sheet.add_argument("--seed", type=non_negative_int, default=0,
                       help="seed of the homes and their looks")
    sheet.add_argument("--width", type=positive_int, default=200)
    sheet.add_argument("--height", type=positive_int, default=150)
    sheet.add_argument("--fov", type=number_in(0.0, 180.0), default=75.0,
                       help="degrees, in (0, 180)")
    sheet.add_argument("--backend", default="auto", choices=("auto", "egl", "osmesa"))
    sheet.add_argument("--preset", default="easy", choices=("easy", "hard"))
    sheet.set_defaults(_run=run_contact_sheet)


def run_contact_sheet(args: argparse.Namespace) -> int:
    """Render and write the sheet (atomically)."""
    if args.out is None:  # the repository's figure, from its root
        args.out = f"docs/contact-sheet{'-hard' if args.preset == 'hard' else ''}.png"
        if not Path("docs").is_dir():
            raise PlissInputError(f"--out: the default {args.out} is the repository's figure, "
                                  "and this folder has no docs/; run from the repository's "
                                  "root or give --out")
    check_output_file(args.out, suffix=".png")  # before minutes of rendering
    image = contact_sheet(default_homes(args.homes, args.seed), per_category=args.per_category,
                          width=args.width, height=args.height, fov=args.fov,
                          backend=args.backend, preset=args.preset, rng=args.seed)
    write_png(args.out, image)
    print(f"wrote {args.out}: {image.shape[1]}x{image.shape[0]} pixels")
    return 0


def write_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write an RGB image as PNG through a temporary file."""
    with atomic_path(path, suffix=".png") as tmp:
        write_image_file(tmp, cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
