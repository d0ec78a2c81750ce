"""Options several subcommands share, defined once so their names, defaults and help agree."""

from __future__ import annotations

import argparse

from pliss.cli.types import (
    non_negative_int,
    number_in,
    probability,
    segment_length,
)
from pliss.errors import PlissInputError
from pliss.places.models import DEFAULT_PRIOR_STRENGTH
from pliss.places.segment_test import UNSUPERVISED_PRIOR_STRENGTH, UNSUPERVISED_TEST_PRIOR_STRENGTH

prior_frames = number_in(1e-3, 1e6, closed_low=True, closed_high=True)
"""Frames' worth of a prior (``--prior-strength`` and its kin): 1e-300 underflowed the
change-point probabilities to NaN, silently."""


def add_seed(parser: argparse.ArgumentParser, what: str = "the whole run") -> None:
    parser.add_argument("--seed", type=non_negative_int, default=0,
                        help=f"seed of {what} (default 0): the same seed gives the same output")


def add_significance(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--significance", type=probability, default=0.01, metavar="A",
                        help="level of the novelty test (default 0.01, the paper's): lower "
                             "takes fewer known places for new and finds fewer new ones")


def add_particles(parser: argparse.ArgumentParser, default: int = 100) -> None:
    parser.add_argument("--particles", type=non_negative_int, default=default, metavar="N",
                        help=f"run-length particles (0: the exact filter; default {default})")


def particle_count(args: argparse.Namespace) -> int | None:
    """``--particles`` as the filters take it: None (the exact filter) for 0."""
    return args.particles or None


def check_learning(args: argparse.Namespace) -> None:
    """``--learn-revisits`` teaches the discovered places a run keeps: refused with
    ``--forget-new-places``, which keeps none."""
    if args.learn_revisits and args.forget_new_places:
        raise PlissInputError("--learn-revisits: teaches the discovered places a run keeps, "
                              "and --forget-new-places keeps none; give one")


def likelihood_power(args: argparse.Namespace) -> float:
    """``--likelihood-power``, checked: it tempers ``--model-choice`` only."""
    if args.likelihood_power != 1.0 and not args.model_choice:
        raise PlissInputError("--likelihood-power: tempers the mixture of --model-choice; "
                              "give both")
    return args.likelihood_power


def add_labeler_options(parser: argparse.ArgumentParser) -> None:
    """The online labeler's options (``pliss run``, ``pliss label``)."""
    add_particles(parser)
    parser.add_argument("--hazard", type=segment_length, default=250.0, metavar="LAMBDA",
                        help="expected place length in frames, > 1 (default 250)")
    add_significance(parser)
    parser.add_argument("--forget-new-places", action="store_true",
                        help="forget a discovered place when its segment ends (default: kept, "
                             "so a revisit gets its label)")
    parser.add_argument("--learn-revisits", action=argparse.BooleanOptionalAction,
                        default=None,
                        help="a discovered place learns from every later segment labeled as "
                             "it (default: on when unsupervised, off with trained places)")
    parser.add_argument("--prior-strength", type=prior_frames, metavar="K",
                        help="frames' worth of the prior alpha0 regularising each segment's "
                             "model: lower finds more changes, and more false ones (default "
                             f"{DEFAULT_PRIOR_STRENGTH:g} with a model, "
                             f"{UNSUPERVISED_PRIOR_STRENGTH:g} unsupervised)")
    parser.add_argument("--test-prior-strength", type=prior_frames, metavar="K",
                        help="frames' worth of alpha0 in the segment estimate the novelty "
                             "test scores (default: --prior-strength with a model, "
                             f"{UNSUPERVISED_TEST_PRIOR_STRENGTH:g} unsupervised; a value "
                             "other than the model's recalibrates its novelty thresholds at the "
                             "start; benchmarks/RESULTS.md)")
    parser.add_argument("--found-place-prior", type=prior_frames, metavar="K",
                        help="frames' worth of the prior alpha0 a place the run finds is "
                             "fitted with (default 10 unsupervised, 1 beside trained places; "
                             "benchmarks/RESULTS.md)")
    parser.add_argument("--shared-views", action="store_true",
                        help="calibrate the novelty test for segments whose frames share a "
                             "view (the model's view ratio) and for models trained on few "
                             "visits: fewer false new places, and fewer true ones; needs a "
                             "model, recalibrates its thresholds at the start unless it was "
                             "trained with --shared-views (benchmarks/RESULTS.md)")
    parser.add_argument("--heldout-null", action="store_true",
                        help="the novelty test at the level measured on held-out training "
                             "visits; needs a model trained with --heldout-null "
                             "(benchmarks/RESULTS.md)")
    parser.add_argument("--model-choice", action="store_true",
                        help="predict each segment's frames by the trained (and discovered) "
                             "places' models as well as its own, weighted by their posterior: "
                             "a segment lasts while its place explains the frames, whichever "
                             "view they show (benchmarks/RESULTS.md)")
    parser.add_argument("--likelihood-power", type=number_in(0.0, 1.0, closed_high=True),
                        default=1.0, metavar="P",
                        help="with --model-choice, the power in (0, 1] on the frames' "
                             "likelihoods in the mixture: consecutive frames share a view and "
                             "are less evidence than independent draws (default 1; 0.05 is "
                             "measured in benchmarks/RESULTS.md)")


def add_views(parser: argparse.ArgumentParser) -> None:
    """Training frames kept as the places' views (``pliss train``, ``pliss fit-places``)."""
    parser.add_argument("--views", action="store_true",
                        help="keep the training frames as each place's views: runs score a "
                             "frame by the mixture of its place's views rather than by one "
                             "DCM (pliss.places.mixture)")


def add_null_options(parser: argparse.ArgumentParser) -> None:
    """The novelty test's null the stored thresholds are calibrated for (``pliss train``,
    ``pliss fit-places``); a run asks for the same one with the labeler's options."""
    parser.add_argument("--shared-views", action="store_true",
                        help="store thresholds for segments whose frames share a view (for "
                             "runs with --shared-views)")
    parser.add_argument("--heldout-null", action="store_true",
                        help="store thresholds at the level measured on held-out training "
                             "visits (for runs with --heldout-null; a label needs two "
                             "visits, or two Sequences, to contribute)")
