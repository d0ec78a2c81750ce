"""Change-point engine speed and memory against peers from PyPI, on the same data and prior.

Prints one table per regime: steps per second and peak memory of PLISS's exact filter beside
``fast-bocpd`` (C, with ``max_run_length = T``) and ``bayesian-changepoint-detection`` (NumPy),
whether all agree on the change points, and the particle filter's per-step time early and late
in a long stream with its memory. Prior mu0=0, kappa0=1, alpha0=1, beta0=1; lambda = 250.

Each case runs in a fresh subprocess so peak resident memory is its own.

Usage: ``python benchmarks/changepoint.py [--quick]``
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from pliss.cli.types import positive_int

LAMBDA = 250.0


def series(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    means = rng.uniform(-5, 5, n // 250 + 1)
    return np.concatenate([rng.normal(m, 1.0, 250) for m in means])[:n]


def changepoints_from_run_lengths(map_run_length: np.ndarray) -> list[int]:
    """The peers' convention: a change wherever the MAP run length drops."""
    r = np.asarray(map_run_length)
    drops = np.flatnonzero(r[1:] < r[:-1]) + 1
    return sorted({int(t - r[t]) for t in drops if t - r[t] > 0})


def peak_rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_case(name: str, n: int, out: str) -> None:
    """Body of one subprocess: run ``name`` on ``n`` samples, dump results to ``out``."""
    data = series(n)
    cp_probability = map_run_length = None
    extra = {}
    if name.startswith("pliss"):
        from pliss.changepoint import ConstantHazard, ExactBOCPD, GaussianModel, ParticleBOCPD

        base = peak_rss_mb()
        model = GaussianModel(mu0=0.0, kappa0=1.0, alpha0=1.0, beta0=1.0)
        if name == "pliss-exact":
            detector = ExactBOCPD(model, ConstantHazard(LAMBDA))
        else:
            # Constant memory: no Viterbi pointers, and only the timed windows are recorded.
            detector = ParticleBOCPD(
                model, ConstantHazard(LAMBDA), n_particles=100, rng=0, map_segmentation=False
            )
        if name == "pliss-exact":
            cp_probability, map_run_length = np.empty(n), np.empty(n, dtype=np.int64)
            start = time.perf_counter()
            for t, x in enumerate(data):
                result = detector.update(x)
                cp_probability[t], map_run_length[t] = result.cp_probability, result.map_run_length
            elapsed = time.perf_counter() - start
            extra["viterbi"] = detector.changepoints().tolist()
        else:
            window = max(1, min(200, n // 10))
            checkpoints = [at for at in (1_000, 10_000, 100_000) if at <= n]
            timed = {at: [] for at in checkpoints}
            cp_probability, map_run_length = np.zeros(1), np.zeros(1, dtype=np.int64)
            start = time.perf_counter()
            for t, x in enumerate(data):
                tick = time.perf_counter()
                detector.update(x)
                for at in checkpoints:
                    if at - 2 * window <= t < at:
                        timed[at].append(time.perf_counter() - tick)
                if t == n // 10:
                    extra["peak_mb_at_tenth"] = peak_rss_mb() - base
            elapsed = time.perf_counter() - start
            for at in checkpoints:
                extra[f"step_us_at_{at}"] = 1e6 * float(np.median(timed[at]))
    elif name == "fast-bocpd":
        from fast_bocpd import BOCPD, GaussianNIG
        from fast_bocpd import ConstantHazard as FastHazard

        base = peak_rss_mb()
        detector = BOCPD(GaussianNIG(0.0, 1.0, 1.0, 1.0), FastHazard(LAMBDA), max_run_length=n)
        cp_probability, map_run_length = np.empty(n), np.empty(n, dtype=np.int64)
        start = time.perf_counter()
        for t, x in enumerate(data):
            posterior, cp_probability[t] = detector.update(x)
            map_run_length[t] = int(np.argmax(posterior))
        elapsed = time.perf_counter() - start
    elif name == "bayesian-changepoint-detection":
        from functools import partial

        from bayesian_changepoint_detection import online_changepoint_detection as ocd

        base = peak_rss_mb()
        start = time.perf_counter()
        matrix, _ = ocd.online_changepoint_detection(
            data, partial(ocd.constant_hazard, LAMBDA), ocd.StudentT(1.0, 1.0, 1.0, 0.0)
        )
        elapsed = time.perf_counter() - start
        # Its row r of column t + 1 is our run length r - 1 after sample t (its row 0 is the
        # prior mass of a change after t, always H).
        grown = matrix[1:, 1:]
        cp_probability = grown[0] / grown.sum(axis=0)
        map_run_length = grown.argmax(axis=0)
    else:
        raise ValueError(name)
    payload = {
        "elapsed": elapsed,
        "peak_mb": peak_rss_mb() - base,
        "cp_probability": cp_probability.tolist(),
        "map_run_length": np.asarray(map_run_length).tolist(),
        **extra,
    }
    with open(out, "w") as handle:
        json.dump(payload, handle)


def measure(name: str, n: int) -> dict | None:
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "result.json")
        proc = subprocess.run(
            [sys.executable, __file__, "--case", name, "--n", str(n), "--out", out],
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            print(f"  {name} failed: {proc.stderr.strip().splitlines()[-1:]}")
            return None
        with open(out) as handle:
            return json.load(handle)


def exact_table(sizes: list[int]) -> None:
    print("\nExact run-length posterior (steps/s, higher is better; peak MB over baseline)")
    header = f"{'T':>7} {'implementation':<32} {'steps/s':>10} {'peak MB':>8} {'ratio':>7} cps"
    print(header)
    print("-" * len(header))
    for n in sizes:
        ours = measure("pliss-exact", n)
        ours_cps = changepoints_from_run_lengths(ours["map_run_length"])
        rows = [("pliss-exact", ours)]
        for peer in ("fast-bocpd", "bayesian-changepoint-detection"):
            if peer == "bayesian-changepoint-detection" and n > 10_000:
                continue
            rows.append((peer, measure(peer, n)))
        for name, result in rows:
            if result is None:
                continue
            rate = n / result["elapsed"]
            ratio = rate / (n / ours["elapsed"])
            same = changepoints_from_run_lengths(result["map_run_length"]) == ours_cps
            diff = np.abs(
                np.array(result["cp_probability"][1:]) - np.array(ours["cp_probability"][1:])
            ).max()
            agree = "same" if same else "DIFFERENT"
            print(
                f"{n:>7} {name:<32} {rate:>10.0f} {result['peak_mb']:>8.1f} {ratio:>7.2f} "
                f"{agree} (max |dP(cp)| {diff:.1e})"
            )
        print(
            f"{'':>7} pliss MAP segmentation (online Viterbi): {len(ours['viterbi'])} change "
            f"points; run-length-drop rule: {len(ours_cps)}"
        )


def particle_table(sizes: list[int]) -> None:
    print("\nParticle filter, N = 100 (median per-step time around t; peak MB over baseline)")
    header = (
        f"{'T':>7} {'step us @1e3':>13} {'@1e4':>9} {'@1e5':>9} {'late/early':>11} "
        f"{'peak MB @T/10':>14} {'@T':>7}"
    )
    print(header)
    print("-" * len(header))
    nan = float("nan")
    for n in sizes:
        result = measure("pliss-particles", n)
        at = {k: result.get(f"step_us_at_{k}", nan) for k in (1_000, 10_000, 100_000)}
        late = at[100_000] if at[100_000] == at[100_000] else at[10_000]
        print(
            f"{n:>7} {at[1_000]:>13.1f} {at[10_000]:>9.1f} {at[100_000]:>9.1f} "
            f"{late / at[1_000]:>11.2f} {result.get('peak_mb_at_tenth', nan):>14.1f} "
            f"{result['peak_mb']:>7.1f}"
        )
    peer = measure("fast-bocpd", 2_000)
    if peer:
        rate = 2_000 / peer["elapsed"]
        print(f"  reference: fast-bocpd exact at T=2,000 runs {rate:.0f} steps/s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny sizes, for CI smoke runs")
    parser.add_argument("--case")
    parser.add_argument("--n", type=positive_int)
    parser.add_argument("--out")
    args = parser.parse_args()
    if args.case:
        run_case(args.case, args.n, args.out)
        return
    print(
        f"machine: {os.cpu_count()} cores; numpy {np.__version__}; date {time.strftime('%Y-%m-%d')}"
    )
    if args.quick:
        exact_table([300])
        particle_table([1_200])
    else:
        exact_table([1_000, 5_000, 10_000])
        particle_table([10_000, 100_000])


if __name__ == "__main__":
    main()
