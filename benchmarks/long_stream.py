"""PLISS over a long stream: how the cost of a frame grows with the frames seen.

A robot recording for an hour at 3-10 Hz gives 10,000-36,000 frames. The particle filter
keeps 100 hypotheses whatever the length; the DCM keeps a registry of the (word, count >=
cap) pairs frames have held, a column of every hypothesis each, and compacts it to the pairs
still held (``pliss.changepoint.models.dcm``), so a step's cost stays flat. One table: CPU
milliseconds a frame over consecutive blocks of a seeded synthetic stream (6 trained places
revisited, D = 1,024, 2,000 counts a frame, visits of 50-300 frames), the registry's size at
each block's end, and the last block's cost beside the first's (the reference) with their
ratio.

Usage: ``python benchmarks/long_stream.py [--frames 20000] [--block 500] [--quick]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from pliss.places import PlaceLabeler, fit_place_models, make_place_stream
from pliss.places.novelty import calibrate_places
from pliss.places.synthetic import training_set


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=20000, help="stream length (default 20000)")
    parser.add_argument("--block", type=int, default=500, help="frames a row (default 500)")
    parser.add_argument("--quick", action="store_true", help="2,000 frames (a smoke run)")
    args = parser.parse_args()
    frames = 2000 if args.quick else args.frames
    stream = make_place_stream(n_known=6, n_unseen=0, dim=1024, frame_total=2000,
                               n_visits=max(frames // 150, 2), dwell=(50, 300), rng=7)
    histograms = stream.histograms[:frames]
    train, labels = training_set(stream, per_place=100, rng=1)
    places = calibrate_places(fit_place_models(train, labels, rng=2), replicates=100, rng=3)
    labeler = PlaceLabeler(places=places, n_particles=100, rng=4)
    print(f"PLISS supervised over {len(histograms)} frames (D=1024, 6 places, N=100)")
    print(f"{'frames':>13} | {'CPU ms/frame':>12} | {'tail registry':>13}")
    costs, labels = [], []
    for start in range(0, len(histograms), args.block):
        block = histograms[start:start + args.block]
        tick = time.process_time()
        labels += [labeler.update(h).label for h in block]
        costs.append(1e3 * (time.process_time() - tick) / len(block))
        registry = len(labeler.segments._tail_values)
        print(f"{start:>6}-{start + len(block) - 1:<6} | {costs[-1]:>12.1f} | {registry:>13}")
    right = np.mean(np.array(labels) == stream.labels[:len(histograms)])
    print(f"frames labeled right: {100 * right:.1f} %")
    print("\n| figure | value | reference (first block) | ratio |")
    print("|---|---|---|---|")
    print(f"| CPU ms a frame, last block | {costs[-1]:.1f} | {costs[0]:.1f} | "
          f"{costs[-1] / costs[0]:.2f} |")


if __name__ == "__main__":
    main()
