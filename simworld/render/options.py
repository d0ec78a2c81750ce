"""The camera and rendering options of ``simworld generate``, apart from the renderer: the
command's parser and ``--help`` import no meshes, textures or GL."""

from __future__ import annotations

import argparse

from pliss.cli.types import non_negative_number, number_in, positive_int
from simworld.render.materials import PRESETS
from simworld.render.platform import BACKENDS


def add_render_arguments(parser: argparse.ArgumentParser) -> None:
    """The camera and rendering options of ``simworld generate``."""
    group = parser.add_argument_group("camera and rendering")
    group.add_argument("--width", type=positive_int, default=320,
                       help="image width, pixels (default 320; the height is its own option)")
    group.add_argument("--height", type=positive_int, default=240,
                       help="image height, pixels (default 240)")
    group.add_argument("--fov", type=number_in(0.0, 180.0), default=65.0,
                       help="horizontal field of view, degrees, in (0, 180)")
    # The image-only options default to None so that --no-render can refuse them by name.
    group.add_argument("--backend", choices=BACKENDS,
                       help="offscreen GL backend (default auto: EGL, else OSMesa)")
    group.add_argument("--preset", choices=tuple(PRESETS),
                       help="appearance difficulty (default easy; hard shares materials "
                            "across categories)")
    group.add_argument("--image-noise", type=non_negative_number,
                       help="Gaussian pixel noise, grey levels (default 0)")
    group.add_argument("--blur", type=non_negative_number, help="Gaussian blur, pixels "
                       "(default 0)")


IMAGE_ONLY_DEFAULTS = {"backend": "auto", "preset": "easy", "image_noise": 0.0, "blur": 0.0}
"""The options of :func:`add_render_arguments` that only the images use, and their defaults."""


def image_only_options(args: argparse.Namespace) -> list[str]:
    """The image-only options given (``--preset``, ...), which a run without images refuses."""
    return [f"--{name.replace('_', '-')}" for name in IMAGE_ONLY_DEFAULTS
            if getattr(args, name) is not None]


def renderer_options(args: argparse.Namespace) -> dict:
    """Keyword arguments of :func:`simworld.render.sequence.sequence_renderer` from
    :func:`add_render_arguments`'s."""
    given = {name: getattr(args, name) for name in IMAGE_ONLY_DEFAULTS}
    chosen = {name: IMAGE_ONLY_DEFAULTS[name] if value is None else value
              for name, value in given.items()}
    return {"width": args.width, "height": args.height, "fov": args.fov,
            "backend": chosen["backend"], "preset": chosen["preset"],
            "noise_std": chosen["image_noise"], "blur_sigma": chosen["blur"]}
