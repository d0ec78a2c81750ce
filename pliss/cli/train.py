"""``pliss train``: a model bundle (codebook, prior, place models) from labeled images."""

from __future__ import annotations

import argparse
from pathlib import Path

from pliss.cli._options import add_null_options, add_seed, add_significance, add_views
from pliss.cli.types import integer_at_least, non_negative_int, positive_int
from pliss.errors import PlissInputError
from pliss.features import KINDS
from pliss.features.registry import get_kind
from pliss.io.atomic import check_replaceable
from pliss.pipeline.training import DEFAULT_WORDS, LABEL_BY, train_model


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sources", metavar="SEQUENCE", nargs="+",
                        help="Sequence with labels.csv, or a folder of one image folder per "
                             "category")
    parser.add_argument("--features", choices=tuple(KINDS), default="centrist3",
                        help="feature kind (default centrist3)")
    parser.add_argument("--every", type=positive_int, default=3, metavar="K",
                        help="train the place models on every K-th frame (default 3)")
    parser.add_argument("--levels", type=non_negative_int, default=1,
                        help="finest spatial-pyramid level (default 1: two levels)")
    parser.add_argument("--words", type=integer_at_least(2),
                        help=f"codebook size of the kinds that learn one (default "
                             f"{DEFAULT_WORDS}; CENTRIST 3x3 has none)")
    parser.add_argument("--by", choices=LABEL_BY, default="category",
                        help="labels: room categories (default) or rooms (place recognition; "
                             "the Sequences must be recordings of one home)")
    parser.add_argument("--replicates", type=positive_int, default=300,
                        help="bootstrap draws of the novelty thresholds (default 300)")
    add_significance(parser)
    parser.add_argument("--untrained", action="append", default=[], metavar="CATEGORY",
                        help="train no place model on this category's frames (repeatable): "
                             "PLISS finds it as a new place and `pliss eval` scores it as "
                             "transition, as the paper's categorization does with every "
                             "category but five")
    add_seed(parser)
    add_null_options(parser)
    add_views(parser)
    parser.add_argument("--out", required=True, metavar="MODEL", help="model folder to write")


def run(args: argparse.Namespace) -> int:
    if args.words is not None and not get_kind(args.features).needs_codebook:
        raise PlissInputError(f"--words: {args.features} learns no codebook (its words are "
                              f"fixed); drop --words or choose another --features")
    check_replaceable(Path(args.out), "model.json")  # before minutes of training, not after
    bundle = train_model(args.sources, kind=args.features, every=args.every, levels=args.levels,
                         n_words=args.words or DEFAULT_WORDS, label_by=args.by,
                         replicates=args.replicates,
                         significance=args.significance, untrained=tuple(args.untrained),
                         shared_views=args.shared_views, heldout_null=args.heldout_null,
                         keep_views=args.views, rng=args.seed)
    bundle.save(args.out)
    counts = ", ".join(f"{n} ({c})" for n, c in bundle.meta["frames_per_label"].items())
    print(f"{args.out}: {bundle.kind} x{bundle.places.dim} bins, {bundle.places.n_labels} "
          f"places: {counts}")
    return 0
