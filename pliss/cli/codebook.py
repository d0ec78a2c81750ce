"""``pliss codebook``: learn a k-means codebook of visual words from images."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pliss.cli._options import add_seed
from pliss.cli.types import integer_at_least, non_negative_int, positive_int
from pliss.features.codebook import save_codebook
from pliss.features.extract import learn_codebook_from_images
from pliss.features.registry import DEFAULT_MAX_SIDE, KINDS
from pliss.io.atomic import check_output_file, check_output_option
from pliss.validation import check_distinct


def add_arguments(parser: argparse.ArgumentParser) -> None:
    kinds = [name for name, kind in KINDS.items() if kind.needs_codebook]
    parser.add_argument("images", nargs="+", metavar="IMAGES",
                        help="image files, folders of images or Sequence folders")
    parser.add_argument("--kind", required=True, choices=kinds,
                        help="feature kind (centrist3 needs no codebook)")
    parser.add_argument("--out", required=True, metavar="CB", help="output codebook .npz")
    parser.add_argument("--words", type=integer_at_least(2), default=256, metavar="K",
                        help="number of words K (default 256)")
    parser.add_argument("--images-used", type=positive_int, default=500, metavar="N",
                        help="images drawn at random from all given (default 500, the paper's)")
    parser.add_argument("--descriptors", type=positive_int, default=100_000, metavar="M",
                        help="descriptors sampled in all, an equal share per image, at "
                             "least one (default 100000)")
    parser.add_argument("--max-side", type=non_negative_int, default=DEFAULT_MAX_SIDE, metavar="PX",
                        help=f"shrink images whose longer side exceeds PX (default "
                             f"{DEFAULT_MAX_SIDE}); 0 keeps every size")
    add_seed(parser)
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    check_output_option(args.out, "--out")
    check_output_file(args.out, suffix=".npz" if Path(args.out).suffix else None)
    check_distinct(args.images, "IMAGES")  # a source twice would be drawn twice as often
    codebook = learn_codebook_from_images(
        args.images, args.kind, n_words=args.words, n_images=args.images_used,
        n_descriptors=args.descriptors, max_side=args.max_side or None, rng=args.seed,
        progress=not args.quiet,
    )
    save_codebook(args.out, codebook)
    print(f"{args.out}: {codebook.n_words} {args.kind} words of width {codebook.width}",
          file=sys.stderr)
    return 0
