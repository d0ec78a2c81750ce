"""The papers' experiments on synthetic homes (PLISS Sec. VII, map labeling Sec. VI).

1. No training data (PLISS VII.A): homes run unsupervised; change points (the filter's MAP
   segmentation) within 20 frames per feature kind (Figure 5a) and place labeling accuracy,
   discovered labels matched one-to-one to rooms (Figure 5b), and how they group the rooms
   (labels found per home, purity, inverse purity: :func:`pliss.eval.clustering`).
2. Place recognition (VII.B, Figure 7): per home, place models of every room trained on every
   3rd frame, tested on the other frames.
3. Categorization, leave one home out (VII.B, Figure 8): trained on every 3rd frame of the
   other homes, tested on the held-out one; discovered labels count as ``transition``. As the
   paper: the VPC data's five categories are trained and every other frame (corridors and
   doorways here) is ``transition``, "any frame not belonging to one of 5 known labels".
   Beside it, all six home categories trained (corridors too) and only doorways
   ``transition``: the run experiment 4 maps, since its maps have corridors.
4. Map labeling (map-labeling paper VI): the held-out homes' PLISS categorization
   distributions (six categories) mapped with the laser viewed area and the visual-SLAM
   trapezium (and the feature fan, an extension), with and without the CRF, beside the
   trajectory-only baseline; the paper's two datasets as the paper ran them: the Albert-B
   lab floor (labs, a corridor, a printer room) on its laser map and the office with glass
   meeting rooms on its visual-SLAM map, PLISS trained on generated buildings of their
   categories and never on the test building (the paper trained on web images), scored
   over the viewed cells and, in the office, over the never-entered meeting rooms; and the
   glass-walled office mapped from the rendered ground-truth view shares with 30 % of frames
   replaced by a wrong label (the scoring: ``benchmarks/map_experiments.py``).

Each runs for the ``easy`` and ``hard`` rendering presets and prints the tables beside the
papers' numbers. Discovered places are kept for revisits in every experiment (the labeler's
default, as in the paper; ``--forget-new-places`` drops each when its segment ends). Usage:
``python benchmarks/experiments.py [--quick] [--homes N] [--kinds centrist3,sift,...]
[--presets easy,hard] [--experiments 1,2,3,4]``.
``--quick``: 3 small homes, CENTRIST 3x3, easy preset only, few particles (a smoke run, not a
measurement).
"""

from __future__ import annotations

import argparse
import importlib.util
import tempfile
import time
from hashlib import sha1
from pathlib import Path

import numpy as np

from pliss.cli.types import non_negative_int, number_in, positive_int, positive_number, probability
from pliss.eval import clustering, frame_accuracy, hungarian_matching, per_category_accuracy
from pliss.eval.changepoints import match_changepoints
from pliss.eval.runs import as_transition_unless
from pliss.features import KINDS, FeatureExtractor, extract_histograms, learn_codebook_from_images
from pliss.io.sequence import Sequence
from pliss.places import PlaceLabeler, fit_place_models, unsupervised_prior
from pliss.places.labeler import DEFAULT_MIN_SEGMENT
from pliss.places.novelty import calibrate_places
from pliss.places.segments import segment_rows

PAPER_CHANGEPOINTS = {"sift": 81.6, "centrist3": 72.3, "centrist5": 77.6, "texton": 67.1}
PAPER_UNSUPERVISED = {"sift": 61.2, "centrist3": 53.9, "centrist5": 58.3, "texton": 52.0}
PAPER_RECOGNITION = {"sift": 84.2, "centrist3": 81.6, "centrist5": 83.0, "texton": 81.2}
PAPER_CATEGORIZATION = {"sift": 44.9, "centrist3": 39.0, "centrist5": 42.2, "texton": 35.9}
PAPER_CATEGORIES = ("bedroom", "kitchen", "living_room", "bathroom", "dining_room")
"""The VPC data's five categories (PLISS Figure 8); any other frame is ``transition``."""
PAPER_MAP = {"laser": "95.5 / 92.8", "vslam": "90.3 / 86.1", "vslam-fan": "not in the paper"}

# The maps' scores, a sibling script loaded by path (the scripts are not a package).
_spec = importlib.util.spec_from_file_location("map_experiments",
                                               Path(__file__).with_name("map_experiments.py"))
map_experiments = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(map_experiments)


def generate(root: Path, seed: int, *, rooms: int | None, preset: str, size, frame_rate: float,
             scene: str | None = None, frames: int | None = None, **building) -> Path:
    """A rendered tour of a procedural home (``building``: ``generate_home``'s options, such
    as its ``categories``) or of a shipped scene."""
    from simworld.generate import generate_home
    from simworld.render.sequence import sequence_renderer
    from simworld.scene import load_scene  # simworld is the harness, imported when used
    from simworld.sequence_writer import write_sequence
    from simworld.trajectory import TrajectoryConfig, make_trajectory

    stem = scene or "home"
    if building:  # the building's whole recipe in its name, so an edited one is made anew
        recipe = repr(sorted((k, repr(v)) for k, v in building.items())).encode()
        stem = "-".join([*sorted(set(building["categories"])), sha1(recipe).hexdigest()[:8]])
    if ((out := root / f"{stem}-{preset}-{seed}") / "sequence.json").is_file():
        return out
    home = load_scene(scene) if scene else generate_home(rooms, rng=seed, **building)
    trajectory = make_trajectory(home, frames, config=TrajectoryConfig(frame_rate=frame_rate),
                                 rng=seed, skip_unreachable=True)
    render = sequence_renderer(home, rng=seed, width=size[0], height=size[1], preset=preset)
    write_sequence(home, trajectory, out, render=render, rng=seed)
    return out


def extractor_for(kind: str, homes: list[Path], seed: int) -> FeatureExtractor:
    codebook = None
    if kind != "centrist3":
        codebook = learn_codebook_from_images(homes, kind, n_words=256, n_images=500, rng=seed,
                                              progress=False)
    return FeatureExtractor(kind, codebook=codebook, levels=1)


def home_data(homes: list[Path], kind: str, seed: int, codebook_homes=None) -> list[tuple]:
    """Per home: its histograms ``(T, D)``, categories ``(T,)`` and rooms ``(T,)``
    (``room-<id>``), with the features of ``kind`` (a codebook learned on ``codebook_homes``,
    default ``homes``)."""
    extractor = extractor_for(kind, homes if codebook_homes is None else codebook_homes, seed)
    data = []
    for home in homes:
        table = extract_histograms(home, extractor, progress=False)
        data.append((table.histograms, table.labels.astype(str),
                     np.array([f"room-{r}" for r in table.room_ids])))
    return data


def label_stream(histograms, *, places=None, alpha0=None, particles, replicates, seed, keep,
                 significance, min_segment=DEFAULT_MIN_SEGMENT, shared_views=False,
                 heldout_null=False, **labeler_options):
    labeler = PlaceLabeler(places=places, alpha0=alpha0, n_particles=particles,
                           significance=significance, calibration_replicates=replicates,
                           keep_new_places=keep, min_segment=min_segment,
                           shared_views=shared_views, heldout_null=heldout_null, rng=seed,
                           **labeler_options)
    results = [labeler.update(h) for h in histograms]
    return np.array([r.label for r in results]), labeler.changepoints(), results


def by_segments(values: np.ndarray, changepoints, results) -> np.ndarray:
    """Per-frame ``values`` (labels or distributions) of a finished run read by segments
    (:mod:`pliss.places.segments`)."""
    return values[segment_rows([r.map_run_length for r in results], changepoints)]


def trained(histograms, labels, *, replicates, seed, significance, groups=None,
            shared_views=False, heldout_null=False, views=False):
    """Place models of ``labels``, their novelty thresholds stored (for segments sharing a
    view with ``shared_views``; at the level of held-out training visits with
    ``heldout_null``), their training frames kept as views with ``views``."""
    places = fit_place_models(histograms, labels, groups=groups, keep_views=views, rng=seed)
    return calibrate_places(places, significance=significance, replicates=replicates,
                            shared_views=shared_views,
                            heldout=(histograms, labels, groups) if heldout_null else None,
                            rng=seed)


def null_options(args) -> dict:
    """``trained``'s null for the scripts' ``--shared-views`` and ``--heldout-null`` (without
    a held-out level a shared-view null is left to the labeler to calibrate, as the results
    of ``benchmarks/RESULTS.md`` were), and its views for ``--views``."""
    return {"shared_views": args.shared_views and args.heldout_null,
            "heldout_null": args.heldout_null, "views": args.views}


def segment_options(args) -> dict:
    """The labeler's segment model for the scripts' ``--model-choice``,
    ``--likelihood-power``, ``--prior-strength`` and ``--test-prior-strength``, and its places'
    learning and fit (``--learn-revisits``, ``--found-place-prior``)."""
    return {"model_choice": args.model_choice, "likelihood_power": args.likelihood_power,
            "learn_revisits": args.learn_revisits, "prior_strength": args.prior_strength,
            "test_prior_strength": args.test_prior_strength,
            "new_place_prior_strength": args.found_place_prior}


def add_segment_options(parser) -> None:
    parser.add_argument("--views", action="store_true", help="trained places keep their "
                        "frames as views (fit_place_models(keep_views=True))")
    parser.add_argument("--model-choice", action="store_true", help="segments predicted by "
                        "the place models too (PlaceLabeler(model_choice=True))")
    parser.add_argument("--likelihood-power", type=number_in(0.0, 1.0, closed_high=True),
                        default=1.0, help="power on the frames' place likelihoods (default 1)")
    parser.add_argument("--learn-revisits", action=argparse.BooleanOptionalAction, help="found "
                        "places learn from later segments labeled as them (default: unsupervised)")
    parser.add_argument("--prior-strength", type=positive_number, metavar="K", help="frames of "
                        "alpha0 in a segment's model (default 50 trained, 100 unsupervised)")
    parser.add_argument("--test-prior-strength", type=positive_number, metavar="K", help="frames "
                        "of alpha0 in the novelty test's (default: the same trained, 20 not)")
    parser.add_argument("--found-place-prior", type=positive_number, metavar="K", help="frames "
                        "of alpha0 a found place is fitted with (default 10 unsupervised, 1 not)")


def add_home_options(parser) -> None:
    """Which homes, features and test the studies of the homes take (losses.py, null_level.py)."""
    parser.add_argument("--preset", default="easy")
    parser.add_argument("--kind", default="centrist3", choices=tuple(KINDS),
                        help="feature kind (default centrist3)")
    parser.add_argument("--homes", type=positive_int, default=6)
    parser.add_argument("--replicates", type=positive_int, default=300)
    parser.add_argument("--significance", type=probability, default=0.01)
    parser.add_argument("--seed", type=non_negative_int, default=0)
    parser.add_argument("--workdir", help="keep the generated homes here (default: temporary)")


def studied_homes(root: Path, args) -> list[tuple]:
    """:func:`home_data` of the experiments' homes for :func:`add_home_options`' ``args``
    (generated into ``root`` unless already there)."""
    return home_data(studied_paths(root, args), args.kind, args.seed)


def studied_paths(root: Path, args) -> list[Path]:
    """The Sequences of the experiments' homes (generated into ``root`` unless there)."""
    return [generate(root, 100 + k, rooms=6, preset=args.preset, size=(320, 240),
                     frame_rate=3.0) for k in range(args.homes)]


def other_homes(data, k: int):
    """Every third frame of every home but ``k``: histograms, categories and each frame's home
    (the training set of a leave-one-home-out fold)."""
    rest = [d for j, d in enumerate(data) if j != k]
    return (np.concatenate([d[0][::3] for d in rest]), np.concatenate([d[1][::3] for d in rest]),
            np.concatenate([np.full(len(d[0][::3]), j) for j, d in enumerate(rest)]))


def category_changes(categories) -> np.ndarray:
    return np.flatnonzero(categories[1:] != categories[:-1]) + 1


def experiment_unsupervised(data, kind, args) -> dict:
    totals = np.zeros((2, 3), int)  # one-to-one, and as the paper words it
    correct = correct_by_segments = frames = pure = inverse = 0
    found = []  # labels discovered per home
    for h, categories, rooms in data:
        alpha0, view_ratio = unsupervised_prior(h, rng=args.seed)
        labels, segmentation, results = label_stream(h, alpha0=alpha0, view_ratio=view_ratio,
                                              particles=args.particles,
                                              replicates=args.replicates, seed=args.seed,
                                              keep=args.keep_new_places,
                                              significance=args.significance,
                                              min_segment=args.min_segment,
                                              **segment_options(args))
        changes = category_changes(categories)
        for row, one_to_one in enumerate((True, False)):
            m = match_changepoints(changes, segmentation, margin=20, one_to_one=one_to_one)
            totals[row] += (m.correct, m.false_positive, m.false_negative)
        matching = hungarian_matching(rooms, labels)
        correct += matching.accuracy * len(h)
        read = hungarian_matching(rooms, by_segments(labels, segmentation, results))
        correct_by_segments += read.accuracy * len(h)
        grouping = clustering(rooms, labels)
        pure, inverse = pure + grouping.purity * len(h), inverse + grouping.inverse_purity * len(h)
        found.append(f"{grouping.n_labels}/{grouping.n_truths}")
        frames += len(h)
    counts = [f"{c}/{fp}/{fn} = {100 * c / max(c + fn, 1):.1f}%" for c, fp, fn in totals]
    return {"counts": counts, "labeling": 100 * correct / frames,
            "labeling_by_segments": 100 * correct_by_segments / frames, "found": found,
            "purity": 100 * pure / frames, "inverse_purity": 100 * inverse / frames}


def experiment_recognition(data, kind, args) -> tuple[float, float]:
    """Accuracy online and read by segments, %."""
    correct = correct_by_segments = frames = 0
    for h, _, rooms in data:
        train = np.arange(len(h)) % 3 == 0
        places = trained(h[train], rooms[train], replicates=args.replicates, seed=args.seed,
                         significance=args.significance, **null_options(args))
        labels, segmentation, results = label_stream(
            h[~train], places=places, particles=args.particles, replicates=args.replicates,
            seed=args.seed, keep=args.keep_new_places, significance=args.significance,
            min_segment=args.min_segment, shared_views=args.shared_views,
            heldout_null=args.heldout_null, **segment_options(args))
        keep, tested = tuple(places.names), (~train).sum()
        read = by_segments(labels, segmentation, results)
        correct += hungarian_matching(rooms[~train], labels, keep=keep).accuracy * tested
        correct_by_segments += hungarian_matching(rooms[~train], read, keep=keep).accuracy * tested
        frames += tested
    return 100 * correct / frames, 100 * correct_by_segments / frames


def experiment_categorization(data, kind, args, *, paper_categories=False):
    """Per-category accuracy tables (with ``average`` over the categories and ``frames``),
    online and read by segments, and per home and reading (trained names, per-frame
    distributions over them)."""
    if paper_categories:
        data = [(h, as_transition_unless(c, PAPER_CATEGORIES), rooms) for h, c, rooms in data]
    readings = ("online", "by segments")
    per_category: dict[str, dict[str, list]] = {reading: {} for reading in readings}
    accuracies: dict[str, list] = {reading: [] for reading in readings}
    outputs: dict[str, list] = {reading: [] for reading in readings}
    for k, (h, categories, _) in enumerate(data):
        train_h, train_c, homes = other_homes(data, k)
        places = trained(train_h, train_c, replicates=args.replicates, seed=args.seed,
                         significance=args.significance, groups=homes, **null_options(args))
        labels, segmentation, results = label_stream(
            h, places=places, particles=args.particles, replicates=args.replicates,
            seed=args.seed, keep=args.keep_new_places, significance=args.significance,
            min_segment=args.min_segment, shared_views=args.shared_views,
            heldout_null=args.heldout_null, **segment_options(args))
        known = list(places.names)
        distributions = np.array([r.distribution[:len(known)] for r in results])
        read = {"online": (labels, distributions),
                "by segments": (by_segments(labels, segmentation, results),
                                by_segments(distributions, segmentation, results))}
        for reading, (read_labels, read_distributions) in read.items():
            scored = np.array(["transition" if lab.startswith("new-") else lab
                               for lab in read_labels])
            for name, value in per_category_accuracy(categories, scored).items():
                per_category[reading].setdefault(name, []).append(
                    (value, (categories == name).sum()))
            accuracies[reading].append(frame_accuracy(categories, scored))
            outputs[reading].append((known, read_distributions))
    tables = {}
    for reading in readings:
        table = {name: 100 * sum(v * n for v, n in rows) / sum(n for _, n in rows)
                 for name, rows in per_category[reading].items()}
        table["average"] = float(np.mean(list(table.values())))
        table["frames"] = 100 * float(np.average(accuracies[reading],
                                                 weights=[len(d[0]) for d in data]))
        tables[reading] = table
    return tables, outputs


def table_cells(table: dict) -> str:
    """A per-category table as one table cell: ``name value, ...`` in %."""
    return ", ".join(f"{name} {value:.1f}" for name, value in table.items())


def experiment_glass(root: Path, args, preset: str) -> dict:
    path = generate(root, args.seed, rooms=None, preset=preset, size=args.size,
                    frame_rate=args.frame_rate, scene="glass_office", frames=args.frames)
    return map_experiments.glass_scores(Sequence(path), noise=0.3, seed=args.seed,
                                        **map_experiments.map_options(args))


def experiment_paper_maps(root: Path, args, preset: str, kind: str) -> dict:
    """The map paper's two datasets (``map_experiments.PAPER_DATASETS``), PLISS trained on
    generated buildings of their categories (every 3rd frame)."""
    def render(root, seed, *, preset, scene=None, **building):
        return generate(root, seed, rooms=None, preset=preset, size=args.size,
                        frame_rate=args.frame_rate, scene=scene,
                        frames=args.frames if scene else None, **building)

    def train(histograms, categories, groups):
        return trained(histograms, categories, replicates=args.replicates, seed=args.seed,
                       significance=args.significance, groups=groups, **null_options(args))

    def run(histograms, places):
        return label_stream(histograms, places=places, particles=args.particles,
                            replicates=args.replicates, seed=args.seed,
                            keep=args.keep_new_places, significance=args.significance,
                            min_segment=args.min_segment, shared_views=args.shared_views,
                            heldout_null=args.heldout_null, **segment_options(args))

    return map_experiments.paper_dataset_scores(
        root, preset, kind, args, generate=render, features=home_data, train=train, run=run,
        buildings=2 if args.quick else map_experiments.TRAINING_BUILDINGS,
        **map_experiments.map_options(args))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--homes", type=positive_int, default=6)
    parser.add_argument("--kinds", default="centrist3,centrist5,sift,texton")
    parser.add_argument("--presets", default="easy,hard")
    parser.add_argument("--particles", type=positive_int, default=100)
    parser.add_argument("--replicates", type=positive_int, default=300)
    parser.add_argument("--seed", type=non_negative_int, default=0)
    parser.add_argument("--significance", type=probability, default=0.01, help="novelty "
                        "test's level (default 0.01)")
    parser.add_argument("--min-segment", type=positive_int, default=DEFAULT_MIN_SEGMENT,
                        help="frames a segment needs before the novelty test (default "
                             f"{DEFAULT_MIN_SEGMENT})")
    parser.add_argument("--shared-views", action="store_true", help="novelty test calibrated "
                        "for segments sharing a view (2-4; PlaceLabeler(shared_views=True))")
    parser.add_argument("--heldout-null", action="store_true", help="novelty test at the level "
                        "of held-out training visits (2-4; PlaceLabeler(heldout_null=True))")
    add_segment_options(parser)
    parser.add_argument("--forget-new-places", dest="keep_new_places", action="store_false",
                        help="forget discovered places at their segment's end (default: kept, "
                             "so a revisit gets the same label, as in the paper)")
    parser.add_argument("--experiments", default="1,2,3,4", help="which to run (e.g. 1,3)")
    map_experiments.add_map_options(parser)
    parser.add_argument("--workdir", help="keep the generated homes here (default: temporary)")
    args = parser.parse_args()
    args.size, args.frame_rate, args.frames = (320, 240), 3.0, None
    kinds, presets = args.kinds.split(","), args.presets.split(",")
    chosen = {int(k) for k in args.experiments.split(",")}
    if args.quick:
        args.homes, args.particles, args.replicates, args.size = 3, 20, 30, (96, 72)
        args.frames = 80
        kinds, presets = ["centrist3"], ["easy"]
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(args.workdir or tmp)
        for preset in presets:
            start = time.perf_counter()
            homes = [generate(root, 100 + k, rooms=4 if args.quick else 6, preset=preset,
                              size=args.size, frame_rate=args.frame_rate, frames=args.frames)
                     for k in range(args.homes)]
            print(f"\n## preset {preset}: {len(homes)} homes "
                  f"({sum(Sequence(h).n_frames for h in homes)} frames"
                  f"{f'; maps --range-power {args.range_power:g}' if args.range_power else ''}"
                  f"{f'; maps at {args.map_resolution:g} m' if args.map_resolution else ''})")
            print("| experiment | feature | measured | paper |\n|---|---|---|---|")
            for kind in kinds:
                data = home_data(homes, kind, args.seed)
                if 1 in chosen:
                    u = experiment_unsupervised(data, kind, args)
                    print(f"| 1. change points within 20, C/FP/FN (one-to-one / as the paper) "
                          f"| {kind} | {' / '.join(u['counts'])} | {PAPER_CHANGEPOINTS[kind]}% |")
                    print(f"| 1. unsupervised labeling (online / read by segments) | {kind} | "
                          f"{u['labeling']:.1f}% / {u['labeling_by_segments']:.1f}% | "
                          f"{PAPER_UNSUPERVISED[kind]}% |")
                    print(f"| 1. labels found / rooms per home; purity / inverse purity | {kind} "
                          f"| {', '.join(u['found'])}; {u['purity']:.1f}% / "
                          f"{u['inverse_purity']:.1f}% | |")
                if 2 in chosen:
                    online, read = experiment_recognition(data, kind, args)
                    print(f"| 2. recognition (online / read by segments) | {kind} | "
                          f"{online:.1f}% / {read:.1f}% | {PAPER_RECOGNITION[kind]}% |")
                if 3 in chosen:
                    tables, _ = experiment_categorization(data, kind, args,
                                                          paper_categories=True)
                    for reading, table in tables.items():
                        print(f"| 3. categorization, the paper's 5 categories + transition "
                              f"({reading}, per category, %) | {kind} | {table_cells(table)} | "
                              f"{PAPER_CATEGORIZATION.get(kind, 'n/a')} (average) |")
                if chosen & {3, 4}:
                    tables, outputs = experiment_categorization(data, kind, args)
                    for reading, table in tables.items():
                        print(f"| 3. categorization, 6 categories (corridor trained) + "
                              f"transition ({reading}, per category, %) | {kind} | "
                              f"{table_cells(table)} | not in the paper |")
                if 4 in chosen and kind == kinds[0]:
                    for reading, runs in outputs.items():
                        for sensor, cell in map_experiments.experiment_maps(
                                homes, runs, **map_experiments.map_options(args)).items():
                            print(f"| 4. map, {sensor}, labels {reading} (CRF / no CRF / "
                                  f"baseline / spread) | {kind} | {cell} | "
                                  f"{PAPER_MAP[sensor]} |")
            if 4 in chosen:
                for (title, reading), c in experiment_paper_maps(root, args, preset,
                                                                 kinds[0]).items():
                    print(f"| 4. the paper's {title}, labels {reading} (PLISS frames; map CRF "
                          f"/ no CRF / baseline / spread) | {kinds[0]} | "
                          f"{map_experiments.paper_dataset_cell(c)} | "
                          f"{map_experiments.PAPER_DATASETS[title].paper} |")
                g = experiment_glass(root, args, preset)
                print(f"| 4. glass office, never-entered rooms ({g['cells']} viewed cells; "
                      f"CRF / baseline / spread) | oracle, 30% noise | {g['crf']:.1f} / "
                      f"{g['baseline']:.1f} / {g['spread']:.1f} | correct vs wrong |")
            print(f"\n({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
