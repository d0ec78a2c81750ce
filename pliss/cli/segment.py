"""``pliss segment``: online Bayesian change-point detection on a series file."""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np

from pliss.changepoint import MODELS, ConstantHazard, segment
from pliss.changepoint.models.dirichlet_multinomial import check_counts
from pliss.changepoint.models.gaussian import MAX_MAGNITUDE
from pliss.cli.types import non_negative_int, positive_int, segment_length
from pliss.errors import PlissInputError
from pliss.io.atomic import BINARY_SUFFIXES, atomic_path, check_output_option, write_text
from pliss.io.series import read_series

PRIOR_KEYS = {
    "gaussian": ("mu0", "kappa0", "alpha0", "beta0"),
    "dirichlet-multinomial": ("alpha0",),
    "dcm": ("alpha0", "prior_strength"),
}


DEFAULT_PARTICLES = 100


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", help="CSV (one column per dimension) or .npy/.npz (array 'data')")
    parser.add_argument("--model", choices=list(MODELS), default="gaussian")
    parser.add_argument("--hazard", type=segment_length, default=250.0, metavar="LAMBDA",
                        help="expected segment length in samples, > 1 (constant hazard "
                             "1/LAMBDA)")
    parser.add_argument("--method", choices=["exact", "particles"], default="exact")
    parser.add_argument("--max-run-length", type=positive_int, metavar="N",
                        help="--method exact: keep run lengths up to N, so a step "
                             "costs O(N), not O(t) (default all: slow past a few thousand "
                             "samples); a segment longer than N is cut into pieces of at most "
                             "N samples")
    parser.add_argument("--particles", type=positive_int, metavar="N",
                        help=f"particles of --method particles (default {DEFAULT_PARTICLES})")
    parser.add_argument("--seed", type=non_negative_int,
                        help="seed of the particle resampling (--method particles; default 0)")
    parser.add_argument("--prior", action="append", default=[], metavar="KEY=VALUE",
                        help="prior parameter, e.g. kappa0=0.1 (gaussian: mu0 kappa0 alpha0 "
                             "beta0; dirichlet-multinomial: alpha0; dcm: alpha0 prior_strength); "
                             "alpha0 of count models may name a .npy file")
    parser.add_argument("--standardize", action="store_true",
                        help="rescale each column to zero mean and unit variance (gaussian)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument("--output", metavar="OUT",
                        help="write per-sample results: .json as with --json, else CSV")


def _parse_prior(items: list[str], model: str, dim: int) -> dict:
    allowed = PRIOR_KEYS[model]
    prior: dict = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in allowed:
            raise PlissInputError(
                f"--prior: expected KEY=VALUE with KEY in {', '.join(allowed)} for model "
                f"{model!r}, got {item!r}")
        if key in prior:
            raise PlissInputError(f"--prior {key}: given twice; give each parameter once")
        if key == "alpha0" and model != "gaussian" and value.endswith(".npy"):
            try:
                prior[key] = np.load(value, allow_pickle=False).astype(float)
            except (OSError, ValueError) as exc:
                raise PlissInputError(f"--prior {key}: cannot read {value} as .npy ({exc})",
                                      source=value) from None
            continue
        try:
            prior[key] = float(value)
        except ValueError:
            raise PlissInputError(f"--prior {key}: expected a number, got {value!r}") from None
        if not abs(prior[key]) <= MAX_MAGNITUDE:  # NaN too
            raise PlissInputError(f"--prior {key}: expected a finite number of magnitude at "
                                  f"most {MAX_MAGNITUDE:g}, got {value!r}")
    if model != "gaussian":
        alpha0 = np.asarray(prior.get("alpha0", 1.0), dtype=float)
        if alpha0.ndim and alpha0.shape != (dim,):  # a .npy of another length
            raise PlissInputError(f"--prior alpha0: expected {dim} values (one per column of "
                                  f"the series), got shape {alpha0.shape}")
        prior["alpha0"] = np.broadcast_to(alpha0, (dim,)).copy()
    return prior


def _check_options(args: argparse.Namespace) -> None:
    """Options the chosen method or model would ignore are refused, and the output checked
    before any work."""
    if args.method == "exact":
        ignored = [o for o, v in (("--particles", args.particles), ("--seed", args.seed))
                   if v is not None]
        if ignored:
            raise PlissInputError(f"{ignored[0]}: read by --method particles only (the exact "
                                  "filter keeps every run length and draws nothing)")
    elif args.max_run_length is not None:
        raise PlissInputError("--max-run-length: read by --method exact only (the particle "
                              "filter keeps --particles hypotheses)")
    if args.standardize and args.model != "gaussian":
        raise PlissInputError(f"--standardize: rescales a gaussian series; model "
                              f"{args.model!r} reads counts")
    check_output_option(args.output, "--output", refused=BINARY_SUFFIXES,
                        writes="JSON (a name ending .json) or else CSV")


def run(args: argparse.Namespace) -> int:
    _check_options(args)
    data = read_series(args.file)
    dim = data.shape[1]
    if args.model == "gaussian" and np.abs(data).max() > MAX_MAGNITUDE:
        row, col = np.unravel_index(np.argmax(np.abs(data)), data.shape)
        raise PlissInputError(f"sample {row}, column {col}: expected a magnitude of at most "
                              f"{MAX_MAGNITUDE:g} (the Gaussian model and --standardize square "
                              f"the values), got {data[row, col]:g}", source=args.file)
    if args.model != "gaussian":
        for k, row in enumerate(data):
            try:
                check_counts(row, dim, name=f"sample {k} (counted from 0)")
            except PlissInputError as exc:
                raise PlissInputError(f"{exc} (model {args.model!r} needs counts)",
                                      source=args.file) from None
        data = data.astype(np.int64)
    elif args.standardize:
        spread = data.std(axis=0)
        data = (data - data.mean(axis=0)) / np.where(spread > 0, spread, 1.0)
    model = MODELS[args.model](**({"dim": dim} if args.model == "gaussian" else {}),
                               **_parse_prior(args.prior, args.model, dim))
    result = segment(data, model, hazard=ConstantHazard(args.hazard), method=args.method,
                     n_particles=args.particles or DEFAULT_PARTICLES,
                     max_run_length=args.max_run_length,
                     rng=(args.seed or 0) if args.method == "particles" else None)
    payload = result.to_dict()
    if args.output is not None:
        out = Path(args.output)
        if out.suffix.lower() == ".json":
            write_text(out, json.dumps(payload))
        else:
            with atomic_path(out) as tmp, tmp.open("w", newline="", encoding="utf-8") as handle:
                writer = csv.writer(handle)
                writer.writerow(("t", "cp_probability", "map_run_length", "changepoint"))
                starts = set(result.changepoints.tolist())
                for t in range(result.n):
                    writer.writerow((t, repr(float(result.cp_probability[t])),
                                     int(result.map_run_length[t]), int(t in starts)))
    if args.json:
        print(json.dumps(payload))
    else:
        print(f"{result.n} samples, {len(result.changepoints)} change points: "
              f"{' '.join(map(str, result.changepoints.tolist()))}")
    return 0
