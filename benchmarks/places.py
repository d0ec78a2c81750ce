"""PLISS place inference: accuracy at the issue's size, speed of the whole update, memory.

Four tables:

1. accuracy on a seeded synthetic stream (5 trained places with revisits plus 2 unseen,
   D = 1,024, a few thousand frames, N = 100): change-point F1 within 20 frames, frame label
   accuracy, frames until each unseen place is labeled new, unsupervised accuracy after
   Hungarian matching, and the novelty test's false-rejection rate at 1% (calibrated, and the
   paper's uncorrected chi-square for comparison);
2. frames per second of the whole PLISS update (N = 100) for D in {1,024, 4,096} and L in
   {5, 39}, beside the raw primitive it cannot beat: one frame's DCM log-likelihood under the
   N + L parameter vectors;
3. peak memory as a stream grows (flat);
4. seconds to train with views (``fit_place_models(keep_views=True)``, which chooses the
   views' ratio by leave-one-out likelihood) beside training without them (the DCM fits).

Usage: ``python benchmarks/places.py [--quick]``
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import numpy as np

from pliss.changepoint import DCMModel
from pliss.changepoint.polya import dcm_log_pmf_sparse
from pliss.eval import f1_score, hungarian_matching
from pliss.places import PlaceLabeler, fit_place_models, learn_prior, make_place_stream
from pliss.places.bootstrap import DEFAULT_LENGTHS, null_statistics
from pliss.places.novelty import Calibration, calibrate, calibrate_places
from pliss.places.synthetic import place_alphas, sample_histograms, training_set


def accuracy_table(dim: int, visits: int, replicates: int, dwell=(60, 200)) -> None:
    print(f"\n1. Accuracy (D={dim}, 5 trained + 2 unseen places, N=100)")
    stream = make_place_stream(dim=dim, n_visits=visits, dwell=dwell, rng=2026)
    histograms, labels = training_set(stream, per_place=100, rng=1)
    tick = time.perf_counter()
    places = fit_place_models(histograms, labels, rng=2)
    places = calibrate_places(places, replicates=replicates, rng=3)
    print(
        f"   {len(stream.histograms)} frames; training + calibration "
        f"{time.perf_counter() - tick:.1f} s"
    )
    labeler = PlaceLabeler(places=places, n_particles=100, rng=4)
    results = [labeler.update(h) for h in stream.histograms]
    predicted = np.array([r.label for r in results])
    created = np.array([r.new_place for r in results])
    f1 = f1_score([stream.changepoints.tolist()], labeler.changepoints(), margin=20)
    known = np.char.startswith(stream.labels, "place-")
    accuracy = np.mean(predicted[known] == stream.labels[known])
    starts = np.r_[0, stream.changepoints]
    delays = []
    for s in starts:
        if stream.labels[s].startswith("unseen"):
            hits = np.flatnonzero(created[s:])
            delays.append(int(hits[0]) if hits.size else -1)
    n = len(stream.histograms)
    sample = np.random.default_rng(5).choice(n, min(500, n), replace=False)
    unsupervised = PlaceLabeler(
        alpha0=learn_prior(stream.histograms[np.sort(sample)]), n_particles=100, rng=6
    )
    found = np.array([unsupervised.update(h).label for h in stream.histograms])
    matched = hungarian_matching(stream.labels, found).accuracy
    print(f"   {'figure':<46} {'measured':>10} {'target':>10}")
    print(f"   {'change points F1 (margin 20)':<46} {f1:>10.3f} {'>= 0.95':>10}")
    print(f"   {'frame label accuracy (trained places)':<46} {accuracy:>10.3f} {'>= 0.95':>10}")
    print(
        f"   {'frames until unseen places are labeled new':<46} "
        f"{','.join(map(str, delays)):>10} {'<= 10':>10}"
    )
    print(f"   {'unsupervised accuracy (Hungarian)':<46} {matched:>10.3f} {'>= 0.90':>10}")
    print(
        f"   {'labels discovered unsupervised / places':<46} "
        f"{len(set(found)):>6} / {len(set(stream.labels))}"
    )
    model = DCMModel(alpha0=places.alpha0)
    alpha = places.alphas[0]
    calibration = calibrate(alpha, model, total=1200, replicates=4 * replicates, rng=7)
    fresh = null_statistics(alpha, model, total=1200, replicates=4 * replicates, rng=8)
    rates = (fresh > calibration.thresholds).mean(axis=0)
    raw = (fresh > calibration.chi_square_threshold).mean(axis=0)
    lengths = [int(m) for m in calibration.lengths]
    print(f"   false-rejection rate at 1%, by segment length {lengths}:")
    print(f"     calibrated   {np.round(100 * rates, 2).tolist()} %  (target 0.5-2 %)")
    print(f"     chi-square   {np.round(100 * raw, 2).tolist()} %  (uncorrected, k-1 = {dim - 1})")


def _steady_labeler(places, dim):
    """A labeler whose thresholds are set, so calibration stays out of the timed loop."""
    lengths = np.array(DEFAULT_LENGTHS)
    labeler = PlaceLabeler(places=places, n_particles=100, rng=0)
    never = Calibration(lengths, np.full(lengths.shape, np.inf), 0.01, np.nan)
    for null in labeler._nulls:
        null.calibration = never
    labeler._default = never
    return labeler


def speed_table(dims, label_counts, frames: int) -> None:
    print(f"\n2. Whole PLISS update, N = 100 particles (frames/s, {frames} frames after warm-up)")
    header = f"   {'D':>5} {'L':>3} {'PLISS frames/s':>15} {'primitive frames/s':>19} {'ratio':>6}"
    print(header)
    rng = np.random.default_rng(0)
    for dim in dims:
        for n_labels in label_counts:
            names = [f"place-{k}" for k in range(n_labels)]
            alphas, _ = place_alphas(names, dim=dim, precision=400.0, sharing=0.5, rng=rng)
            stream = np.vstack([sample_histograms(alphas[n], 40, 1200, rng) for n in names[:5]])
            labels = np.repeat(names[:5], 40)
            places = fit_place_models(stream, labels, rng=0)
            places = places.__class__(
                names=tuple(names),
                alphas=np.array([alphas[n] for n in names]),
                alpha0=places.alpha0,
                frame_total=1200.0,
            )
            labeler = _steady_labeler(places, dim)
            warm = stream[: min(150, len(stream))]
            for h in warm:
                labeler.update(h)
            data = np.vstack([stream] * (frames // len(stream) + 1))[:frames]
            tick = time.perf_counter()
            for h in data:
                labeler.update(h)
            rate = frames / (time.perf_counter() - tick)
            params = np.vstack([labeler.filter.states["alpha"], places.alphas])
            tick = time.perf_counter()
            for h in data:
                dcm_log_pmf_sparse(h, params)
            primitive = frames / (time.perf_counter() - tick)
            print(
                f"   {dim:>5} {n_labels:>3} {rate:>15.0f} {primitive:>19.0f} "
                f"{primitive / rate:>6.1f}"
            )


def memory_table(lengths) -> None:
    print("\n3. Peak resident memory over a long stream (D=256, L=5, N=100)")
    rng = np.random.default_rng(1)
    names = [f"place-{k}" for k in range(5)]
    alphas, _ = place_alphas(names, dim=256, precision=200.0, sharing=0.5, rng=rng)
    pool = np.vstack([sample_histograms(alphas[n], 200, 400, rng) for n in names])
    places = fit_place_models(pool, np.repeat(names, 200), rng=0)
    labeler = _steady_labeler(places, 256)
    base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    order = np.concatenate([np.arange(k * 200, (k + 1) * 200) for k in range(5)])
    done = 0
    print(f"   {'frames':>8} {'peak MB over start':>19}")
    for target in lengths:
        while done < target:
            labeler.update(pool[order[done % len(order)]])
            done += 1
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - base
        print(f"   {done:>8} {peak:>19.1f}")


def views_table(dim: int, per_place: list[int]) -> None:
    print(f"\n4. Training with views (D={dim}, 5 places of frames in visits of 20 sharing a "
          "view; seconds)")
    stream = make_place_stream(dim=dim, n_visits=10, dwell=(60, 200), rng=2026)
    print(f"   {'frames a place':>15} {'without views':>14} {'with views':>11} {'ratio':>7} "
          f"{'view ratio (moment / left out)':>31}")
    for n in per_place:
        histograms, labels = training_set(stream, per_place=n, view_concentration=2000.0,
                                          rng=1)
        tick = time.perf_counter()
        fit_place_models(histograms, labels, rng=2)
        plain = time.perf_counter() - tick
        tick = time.perf_counter()
        places = fit_place_models(histograms, labels, keep_views=True, rng=2)
        kept = time.perf_counter() - tick
        ratios = f"{places.view_ratio:.2f} / {places.views.ratio:.2f}"
        print(f"   {n:>15} {plain:>14.2f} {kept:>11.2f} {kept / plain:>7.1f} {ratios:>31}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes, for CI smoke runs")
    args = parser.parse_args()
    print(
        f"machine: {os.cpu_count()} cores; numpy {np.__version__}; date {time.strftime('%Y-%m-%d')}"
    )
    if args.quick:
        accuracy_table(dim=32, visits=9, replicates=60, dwell=(30, 60))
        speed_table([64], [5], frames=100)
        memory_table([200, 400])
        views_table(64, [40])
    else:
        accuracy_table(dim=1024, visits=24, replicates=300)
        speed_table([1024, 4096], [5, 39], frames=1000)
        memory_table([1_000, 10_000, 100_000])
        views_table(1024, [100, 400, 1000])


if __name__ == "__main__":
    main()
