"""``pliss run``: PLISS online over a Sequence, per-frame results written to a RUN folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pliss.cli._options import (
    add_labeler_options,
    add_seed,
    check_learning,
    likelihood_power,
    particle_count,
)
from pliss.cli.types import non_negative_int, positive_int
from pliss.errors import PlissInputError
from pliss.features import KINDS
from pliss.io.run import read_run
from pliss.pipeline.bundle import ModelBundle
from pliss.pipeline.online import run_sequence
from pliss.places.frames import NEW_PLACE_PREFIX
from pliss.places.labeler import DEFAULT_CALIBRATION_REPLICATES


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sequence", metavar="SEQUENCE", help="Sequence folder with frames/")
    parser.add_argument("--model", metavar="MODEL", help="model folder (pliss train; trained "
                        "with --views, its places score frames by their views)")
    parser.add_argument("--unsupervised", action="store_true",
                        help="no trained places: discover them (with --model: its features and "
                             "prior only)")
    parser.add_argument("--features", choices=tuple(KINDS),
                        help="unsupervised without --model: feature kind (codebook-free kinds "
                             "only; default centrist3; a model brings its own)")
    parser.add_argument("--levels", type=non_negative_int,
                        help="unsupervised without --model: finest spatial-pyramid level "
                             "(default 1: two levels; a model brings its own)")
    add_labeler_options(parser)
    parser.add_argument("--replicates", type=positive_int,
                        default=DEFAULT_CALIBRATION_REPLICATES,
                        help="bootstrap draws calibrating each discovered place (default "
                             f"{DEFAULT_CALIBRATION_REPLICATES})")
    add_seed(parser)
    parser.add_argument("--resume", action="store_true", help="continue an interrupted RUN")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace an existing RUN (kept until the new one completes)")
    parser.add_argument("--out", required=True, metavar="RUN", help="RUN folder")


def run(args: argparse.Namespace) -> int:
    check_learning(args)
    particles = particle_count(args)
    if args.model is None and not args.unsupervised:
        raise PlissInputError("give --model MODEL or --unsupervised")
    bundle = ModelBundle.load(args.model) if args.model else None
    kind, levels = _features(args, bundle)
    try:
        _run(args, bundle, kind, levels, particles)
    except KeyboardInterrupt:
        if not args.overwrite and (Path(args.out) / "run.json").is_file():
            print(f"pliss run: {args.out} keeps the frames it labeled; run the same command "
                  "with --resume to continue it", file=sys.stderr)
        raise
    recorded = read_run(args.out)
    new = [n for n in recorded.label_names if n.startswith(NEW_PLACE_PREFIX)]
    print(f"{args.out}: {len(recorded.frames)} frames, {len(recorded.label_names)} labels "
          f"({len(new)} discovered)")
    return 0


def _run(args: argparse.Namespace, bundle: ModelBundle | None, kind: str, levels: int,
         particles: int) -> None:
    run_sequence(args.sequence, args.out, bundle=bundle, model_path=args.model,
                 unsupervised=args.unsupervised, kind=kind, levels=levels,
                 particles=particles, expected_length=args.hazard,
                 significance=args.significance, replicates=args.replicates, seed=args.seed,
                 keep_new_places=not args.forget_new_places,
                 learn_revisits=args.learn_revisits,
                 prior_strength=args.prior_strength, shared_views=args.shared_views,
                 heldout_null=args.heldout_null, model_choice=args.model_choice,
                 likelihood_power=likelihood_power(args),
                 found_place_prior=args.found_place_prior,
                 test_prior_strength=args.test_prior_strength, resume=args.resume,
                 overwrite=args.overwrite)


def _features(args: argparse.Namespace, bundle: ModelBundle | None) -> tuple[str, int]:
    """The run's feature kind and pyramid level: the model's, which ``--features`` and
    ``--levels`` may repeat but not contradict (its places live in its histograms' space)."""
    if bundle is None:
        return (args.features or "centrist3", 1 if args.levels is None else args.levels)
    for option, given, trained in (("--features", args.features, bundle.kind),
                                   ("--levels", args.levels, bundle.levels)):
        if given is not None and given != trained:
            raise PlissInputError(f"{option}: the model {args.model} was trained with {trained}, "
                                  f"got {given}; drop {option} or train a model with it")
    return bundle.kind, bundle.levels
