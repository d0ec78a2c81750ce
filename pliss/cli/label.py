"""``pliss label``: PLISS online over a histogram stream, with or without trained places."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from pliss.cli._options import (
    add_labeler_options,
    add_seed,
    check_learning,
    likelihood_power,
    particle_count,
)
from pliss.cli.types import positive_int, probability
from pliss.errors import PlissInputError
from pliss.io.atomic import BINARY_SUFFIXES, atomic_path, check_output_option
from pliss.places.histfile import check_same_features, model_features, read_histograms
from pliss.places.labeler import DEFAULT_CALIBRATION_REPLICATES, PlaceLabeler
from pliss.places.models import PlaceModels
from pliss.places.prior import unsupervised_prior

DEFAULT_PRIOR_SAMPLE = 500


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("hist", metavar="HIST.npz", help="histograms (T, D)")
    parser.add_argument("--places", metavar="PLACES", help="trained models (pliss fit-places)")
    add_labeler_options(parser)
    parser.add_argument("--new-label-prior", type=probability, default=0.75, metavar="P",
                        help="p(new | a new label is created); the other labels share the "
                             "rest (default 0.75, the paper's)")
    parser.add_argument(
        "--prior-sample",
        type=positive_int,
        help=f"unsupervised: frames of the stream the prior alpha0 is fitted to (default "
             f"{DEFAULT_PRIOR_SAMPLE})",
    )
    parser.add_argument(
        "--replicates", "--calibration-replicates",  # the name of pliss run's and train's
        dest="calibration_replicates",
        type=positive_int,
        default=DEFAULT_CALIBRATION_REPLICATES,
        metavar="R",
        help="bootstrap draws when a discovered place is calibrated (default "
             f"{DEFAULT_CALIBRATION_REPLICATES})",
    )
    add_seed(parser)
    parser.add_argument(
        "--json",
        action="store_true",
        help='print {"labels", "changepoints", "new_places", "forgotten"}',
    )
    parser.add_argument("--output", metavar="OUT", help="per-frame CSV")


def _check_options(args: argparse.Namespace) -> None:
    check_learning(args)
    if args.places is not None and args.prior_sample is not None:
        raise PlissInputError("--prior-sample: fits the prior of an unsupervised run; the "
                              "trained --places carry their own")
    if args.places is not None and Path(args.places).is_dir():
        hint = " (pliss train's model folder holds places.npz)" if (
            Path(args.places) / "places.npz").is_file() else ""
        raise PlissInputError(f"--places: expected a file of place models, found a "
                              f"folder{hint}", source=args.places)
    check_output_option(args.output, "--output", refused=(".json", *BINARY_SUFFIXES),
                        writes="CSV", hint="--json prints JSON")


def run(args: argparse.Namespace) -> int:
    _check_options(args)
    n_particles = particle_count(args)
    places = PlaceModels.load(args.places) if args.places else None
    histograms, _ = read_histograms(args.hist, dim=None if places is None else places.dim)
    if places is not None:
        check_same_features(args.hist, places.meta.get("features")
                            or model_features(args.places), args.places)
    rng = np.random.default_rng(args.seed)
    alpha0 = view_ratio = None
    if places is None:  # as the paper: the prior from a random sample of the stream's frames
        alpha0, view_ratio = unsupervised_prior(
            histograms, sample=args.prior_sample or DEFAULT_PRIOR_SAMPLE, tiles=True, rng=rng)
    labeler = PlaceLabeler(
        places=places,
        alpha0=alpha0,
        expected_length=args.hazard,
        n_particles=n_particles,
        significance=args.significance,
        new_label_prior=args.new_label_prior,
        keep_new_places=not args.forget_new_places,
        learn_revisits=args.learn_revisits,
        calibration_replicates=args.calibration_replicates,
        prior_strength=args.prior_strength,
        test_prior_strength=args.test_prior_strength,
        new_place_prior_strength=args.found_place_prior,
        shared_views=args.shared_views,
        view_ratio=view_ratio,
        heldout_null=args.heldout_null,
        model_choice=args.model_choice,
        likelihood_power=likelihood_power(args),
        rng=rng,
    )
    results = [labeler.update(h) for h in histograms]
    changepoints = labeler.changepoints().tolist()
    if args.output is not None:
        with atomic_path(args.output) as tmp, tmp.open("w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(
                ("frame", "label", "p_label", "cp_probability", "map_run_length", "new_place")
            )
            for r in results:
                writer.writerow(
                    (
                        r.frame,
                        r.label,
                        f"{r.p_label:.6g}",
                        f"{r.cp_probability:.6g}",
                        r.map_run_length,
                        int(r.new_place),
                    )
                )
    forgotten = [{"frame": r.frame, "label": name} for r in results for name in r.forgotten]
    dropped = {entry["label"] for entry in forgotten}
    new_places = [{"frame": r.frame, "label": r.label} for r in results
                  if r.new_place and r.label not in dropped]
    if args.json:
        print(
            json.dumps(
                {
                    "labels": [r.label for r in results],
                    "changepoints": changepoints,
                    "new_places": new_places,
                    "forgotten": forgotten,
                }
            )
        )
    else:
        print(
            f"{len(results)} frames, {len(changepoints)} change points, "
            f"{len(new_places)} new places: "
            + ", ".join(f"{p['label']}@{p['frame']}" for p in new_places)
            + (f" ({len(forgotten)} dropped again as false alarms)" if forgotten else "")
        )
    return 0
