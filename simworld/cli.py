"""The ``simworld`` command line: ``generate`` a Sequence, ``show`` one, list ``scenes``.

Exit status 0 on success, 2 on bad input (a :class:`~pliss.errors.PlissInputError`, printed as
one line naming the file and field).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from pliss.cli import run_guarded
from pliss.cli.types import (
    integer_at_least,
    keyed,
    non_negative_int,
    non_negative_number,
    number_range,
    positive_int,
    positive_number,
)
from pliss.errors import PlissInputError
from pliss.io.atomic import check_output_file, check_replaceable

MAX_ROOMS = 15
"""Rooms of the largest procedural home: ``simworld.generate``'s categories and the corridor
(imported lazily, so the constant is repeated here; a test holds the two equal)."""


def _home(args):
    if args.scene:
        from simworld.scene import load_scene

        return load_scene(args.scene)
    if args.plan:
        from simworld.floorplans import load_plan

        return load_plan(args.plan, args.plan_format)
    from simworld.generate import generate_home

    categories = None
    if args.categories is not None:
        categories = [c.strip() for c in args.categories.split(",")]
    options = {} if args.strip_depth is None else {"depth": args.strip_depth}
    if args.room_width:
        options["widths"] = dict(args.room_width)
    return generate_home(args.rooms, rng=args.seed, categories=categories, **options)


def _renderer(home, args):
    """The renderer of ``simworld.render`` behind the seam of ``write_sequence``."""
    try:
        from simworld.render.sequence import sequence_renderer
    except ImportError as exc:
        raise PlissInputError(
            f"rendering is not available ({exc}); pass --no-render for an image-less Sequence"
        ) from None
    from simworld.render.options import renderer_options

    return sequence_renderer(home, rng=args.seed, **renderer_options(args))


def generate(args) -> int:
    from simworld.home import CATEGORIES
    from simworld.laser import LaserModel
    from simworld.sequence_writer import write_sequence
    from simworld.trajectory import TrajectoryConfig, make_trajectory

    start = time.perf_counter()
    check_replaceable(Path(args.out), "sequence.json")  # before the home's work, not after
    home = _home(args)
    config = TrajectoryConfig(speed=args.speed, frame_rate=args.frame_rate,
                              yaw_policy=args.yaw_policy)
    trajectory = make_trajectory(home, args.frames, config=config, rng=args.seed,
                                 skip_unreachable=args.skip_unreachable)
    laser = LaserModel(glass=args.laser_glass, sigma=args.laser_noise)
    render = None if args.no_render else _renderer(home, args)
    camera = None
    if render is None:  # the camera block still records the camera the options give
        from simworld.render.camera import camera_from_degrees

        camera = camera_from_degrees(args.width, args.height, args.fov)
    write_sequence(home, trajectory, args.out, laser=laser, render=render, camera=camera,
                   rng=args.seed)
    print(f"wrote {args.out}: {len(home.rooms)} rooms, {len(home.doors)} doors, "
          f"{len(trajectory.poses)} frames, {'no ' if render is None else ''}images "
          f"({time.perf_counter() - start:.1f} s)")
    if trajectory.skipped:
        print(f"skipped unreachable rooms {list(trajectory.skipped)}")
    if args.frames is not None:  # a given length may end the tour early: said, not hidden
        from pliss.io.sequence import Sequence

        entered = set(Sequence(args.out).room_ids.tolist())
        missed = [f"{room.id} ({room.category})" for room in home.rooms
                  if room.enterable and room.id not in entered
                  and room.id not in trajectory.skipped]
        if missed:
            print(f"note: the {args.frames} frames never enter rooms {', '.join(missed)} "
                  "(the tour is cut there; leave --frames out for a whole tour)")
    unknown = [c for c in home.category_names if c not in CATEGORIES]
    if unknown:  # a scene's own category, or a typo of a known one
        looks = "" if render is None else "draw the default mix of materials and "
        print(f"note: categories {unknown} are not simworld's ({', '.join(CATEGORIES)}): "
              f"their rooms {looks}get no furniture of their own (only what the scene places)")
    return 0


def show(args) -> int:
    from simworld.show import show_sequence

    if args.out is not None:
        check_output_file(args.out, suffix=".png")
    out = show_sequence(args.sequence, args.out, n_scans=args.scans)
    print(f"wrote {out}")
    return 0


def scenes(args) -> int:
    from simworld.scene import SCENES_DIR, list_scenes

    for name in list_scenes():
        print(f"{name}\t{SCENES_DIR / (name + '.yaml')}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="simworld",
                                     description="Synthetic homes with exact ground truth.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    gen = sub.add_parser("generate", help="write a Sequence of a tour through a home")
    source = gen.add_mutually_exclusive_group()
    source.add_argument("--scene", help="scene YAML file (or the name of a shipped scene)")
    source.add_argument("--plan", help="floor plan file (R2V .txt or HouseExpo .json)")
    gen.add_argument("--seed", type=non_negative_int, default=0,
                     help="seed of the procedural home, the tour and the sensor noise")
    gen.add_argument("--plan-format", choices=("r2v", "houseexpo"),
                     help="format of --plan (default: from the file's suffix)")
    gen.add_argument("--rooms", type=integer_at_least(3, MAX_ROOMS),
                     help=f"rooms of a procedural home, the corridor one of them (3 to "
                     f"{MAX_ROOMS}, default 8)")
    gen.add_argument("--categories", metavar="C,C,...", help="a procedural building of these "
                     "rooms besides the corridor, e.g. lab,lab,printer_room (default: a home's)")
    gen.add_argument("--strip-depth", type=number_range(2.0, 20.0), metavar="LOW,HIGH",
                     help="range of a procedural building's strip depths, m (default 3.2,4.6)")
    gen.add_argument("--room-width", type=keyed(number_range(2.0, 20.0)), action="append",
                     metavar="C=LOW,HIGH", help="range of a category's room widths along the "
                     "corridor, m, e.g. office=6,10 (repeatable; default: the category's own)")
    gen.add_argument("--frames", type=positive_int,
                     help="frames (default: one tour plus revisits)")
    gen.add_argument("--no-render", action="store_true", help="write no images")
    from simworld.render.options import add_render_arguments  # no meshes, no GL

    add_render_arguments(gen)
    gen.add_argument("--skip-unreachable", action="store_true",
                     help="tour only the rooms the robot can reach (the rest are counted)")
    gen.add_argument("--speed", type=positive_number, default=0.5, help="m/s")
    gen.add_argument("--frame-rate", type=positive_number, default=10.0, help="Hz")
    gen.add_argument("--yaw-policy", default="mixed", choices=("ahead", "look_around", "mixed"))
    gen.add_argument("--laser-glass", default="transparent",
                     choices=("transparent", "opaque", "specular"))
    gen.add_argument("--laser-noise", type=non_negative_number, default=0.01,
                     help="range noise, m")
    gen.add_argument("--out", required=True, help="Sequence folder to write")
    gen.set_defaults(_run=generate)
    sh = sub.add_parser("show", help="draw a Sequence's plan, trajectory and scans as a PNG")
    sh.add_argument("sequence", help="Sequence folder")
    sh.add_argument("--out", help="PNG path (default: SEQUENCE/plan.png)")
    sh.add_argument("--scans", type=non_negative_int,
                    help="scans to draw, spread over the run (at most one a frame; default 4 "
                    "when the Sequence has scans)")
    sh.set_defaults(_run=show)
    sc = sub.add_parser("scenes", help="list the shipped scenes")
    sc.set_defaults(_run=scenes)
    from simworld.render.contact_sheet import add_contact_sheet_command

    add_contact_sheet_command(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (0 ok, 2 bad input)."""
    args = build_parser().parse_args(argv)
    if getattr(args, "out", None) == "":
        print(f"simworld {args.command}: error: --out: expected a path, got ''", file=sys.stderr)
        return 2
    if args.command == "generate" and args.plan_format and not args.plan:
        print("simworld generate: error: --plan-format needs --plan", file=sys.stderr)
        return 2
    if args.command == "generate" and (args.scene or args.plan):
        shaping = (("--rooms", args.rooms), ("--categories", args.categories),
                   ("--strip-depth", args.strip_depth), ("--room-width", args.room_width))
        given = [name for name, value in shaping if value is not None]
        if given:
            print(f"simworld generate: error: {given[0]} shapes a procedural building; it does "
                  f"not apply to --{'scene' if args.scene else 'plan'}", file=sys.stderr)
            return 2
    if args.command == "generate" and args.no_render:
        from simworld.render.options import image_only_options

        if given := image_only_options(args):
            print(f"simworld generate: error: {given[0]} shapes the images; --no-render writes "
                  "none", file=sys.stderr)
            return 2
    return run_guarded(f"simworld {args.command}", lambda: args._run(args))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
