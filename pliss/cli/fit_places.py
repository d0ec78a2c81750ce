"""``pliss fit-places``: place models and calibrated novelty thresholds from labeled histograms."""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np
from tqdm import tqdm

from pliss.cli._options import add_null_options, add_seed, add_significance, add_views
from pliss.cli.types import positive_int
from pliss.places.fitting import fit_place_models
from pliss.places.histfile import histogram_features, read_histograms
from pliss.places.novelty import calibrate_places


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("hist", metavar="HIST.npz", help="histograms (T, D) and labels (T,)")
    parser.add_argument("--out", required=True, metavar="PLACES", help="output .npz")
    parser.add_argument(
        "--include",
        action="append",
        default=[],
        metavar="LABEL",
        help="train on frames labeled LABEL too (e.g. transition)",
    )
    parser.add_argument(
        "--prior-sample",
        type=positive_int,
        default=500,
        help="frames the prior alpha0 is fitted to (drawn at random)",
    )
    add_significance(parser)
    parser.add_argument(
        "--replicates",
        type=positive_int,
        default=300,
        help="bootstrap draws per label for the novelty thresholds",
    )
    add_null_options(parser)
    add_views(parser)
    add_seed(parser)


def run(args: argparse.Namespace) -> int:
    histograms, labels = read_histograms(args.hist, need_labels=True)
    features = histogram_features(args.hist)
    rng = np.random.default_rng(args.seed)
    places = fit_place_models(
        histograms, labels, prior_sample=args.prior_sample, include=tuple(args.include),
        keep_views=args.views, rng=rng
    )
    with tqdm(total=places.n_labels + 1, desc="novelty thresholds", unit="place",
              disable=None, leave=False) as bar:
        places = calibrate_places(
            places,
            significance=args.significance,
            replicates=args.replicates,
            shared_views=args.shared_views,
            heldout=(histograms, labels, None) if args.heldout_null else None,
            rng=rng,
            progress=bar.update,
        )
    if features is not None:  # so that `pliss label` can refuse histograms of other features
        places = dataclasses.replace(places, meta={**places.meta, "features": features})
    places.save(args.out)
    counts = ", ".join(f"{n} ({c})" for n, c in zip(places.names, places.train_counts, strict=True))
    print(f"{places.n_labels} place models of {places.dim} bins: {counts} -> {args.out}")
    return 0
