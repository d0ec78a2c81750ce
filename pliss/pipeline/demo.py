"""``pliss demo``: the whole job on small synthetic homes, ending in a report with figures.

Steps (each prints a line): generate and render ``n_train`` procedural homes and one test
home with ``simworld generate`` (run as a separate program: ``pliss`` never imports
``simworld``; they meet in the Sequence format), train CENTRIST 3x3 place models on the
training homes (``every`` 3rd frame), run PLISS online on the test home, label its map with
and without the CRF, evaluate, run PLISS unsupervised on the same home, and write
``report.md`` with the Figure-1-like strips, the labeled maps and the metric tables.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from pliss.errors import PlissInputError
from pliss.io.atomic import write_text
from pliss.io.sequence import Sequence
from pliss.io.text import JSON_ERRORS, read_text
from pliss.places.frames import NEW_PLACE_PREFIX

DEMO_HOMES = (5, 6, 7)  # seeds of the training homes, then the test home
DEMO_ROOMS = 4  # corridor, living room, kitchen, bathroom: every home has every category
DEMO_FRAME_RATE = 3.0  # Hz: one whole tour of a 4-room home in about 250-300 frames


def generate_home(out: Path, *, seed: int, rooms: int, frames: int | None, width: int,
                  height: int, preset: str = "easy", scene: str | None = None,
                  frame_rate: float = DEMO_FRAME_RATE, remake: bool = False) -> Path:
    """Write a rendered Sequence with ``simworld generate`` (a subprocess); one written before
    of this image size (and frame count, given) is kept unless ``remake``."""
    if not remake and _made_so(out, frames=frames, width=width, height=height):
        return out
    # The simworld of this interpreter, wherever it is installed (no script on PATH needed).
    command = [sys.executable, "-m", "simworld", "generate", "--seed", str(seed),
               "--width", str(width), "--height", str(height), "--preset", preset,
               "--frame-rate", str(frame_rate), "--out", str(out)]
    command += ["--frames", str(frames)] if frames else []
    command += ["--scene", scene] if scene else ["--rooms", str(rooms)]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        # Its own one-line error (the last line: a traceback ends with its exception).
        lines = done.stderr.strip().splitlines() or [f"exit status {done.returncode}"]
        reason = lines[-1].removeprefix("simworld generate: error: ")
        raise PlissInputError(f"simworld generate failed: {reason}", source=str(out))
    return out


def _made_so(path: Path, *, frames: int | None, width: int, height: int) -> bool:
    """Whether ``path`` holds a rendered Sequence of this image size and, given, frame count
    (the seed is in the folder's name; the demo's own ``demo.json`` tells the rest)."""
    if not (path / "sequence.json").is_file():
        return False
    try:
        sequence = Sequence(path)
        camera = sequence.camera
    except PlissInputError:  # damaged: made again
        return False
    return (camera is not None and (camera.width, camera.height) == (width, height)
            and (frames is None or sequence.n_frames == frames))


def home_seeds(seed: int) -> tuple[int, ...]:
    """The seeds of the demo's homes (the training homes, then the test home) for ``seed``:
    5, 6, 7 for the default 0, the next three for 1, and so on."""
    return tuple(home + len(DEMO_HOMES) * seed for home in DEMO_HOMES)


def _demo_folder(out: Path) -> bool:
    """Refuse an output folder that is not a demo's (it is written into, not replaced);
    return whether it had to be made."""
    if out.exists() and not out.is_dir():
        raise PlissInputError("exists and is not a folder; expected the demo's output folder",
                              source=str(out))
    if out.is_dir() and any(out.iterdir()) and not any(
            (out / marker).exists() for marker in ("demo.json", "report.md")):
        raise PlissInputError("a folder that holds no demo.json is already there, so it is not "
                              "an earlier demo's; refusing to write into it (choose another "
                              "--out or remove it)", source=str(out))
    made = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise PlissInputError("cannot create the folder: a file is in the way",
                              source=str(out)) from None
    return made


def demo(out: str | os.PathLike, *, frames: int | None = None, width: int = 160, height: int = 120,
         particles: int = 50, seed: int = 0, log=print) -> Path:
    """Run the demo into ``out`` (its homes kept for the next run of the same options);
    returns the report's path."""
    if os.fspath(out) == "":  # Path("") is the working folder
        raise PlissInputError("--out: expected a folder, got ''")
    out = Path(out)
    made = _demo_folder(out)
    try:
        return _demo(out, frames=frames, width=width, height=height, particles=particles,
                     seed=seed, log=log)
    except BaseException:
        if made:  # a folder this call made holds nothing complete: no half-written demo
            shutil.rmtree(out, ignore_errors=True)
        raise


def _demo(out: Path, *, frames, width, height, particles, seed, log) -> Path:
    from pliss.eval.report import write_report
    from pliss.pipeline.online import run_sequence
    from pliss.pipeline.run_report import run_section
    from pliss.pipeline.training import train_model

    homes_made = {"frames": frames, "width": width, "height": height}
    # Homes are kept only when demo.json says they were made so; without it (an earlier
    # version's folder) a given frame count and the image size are checked, a whole tour not.
    earlier = None
    if (out / "demo.json").is_file():
        try:
            earlier = json.loads(read_text(out / "demo.json"))
        except JSON_ERRORS:
            pass
        remake = not isinstance(earlier, dict) or earlier.get("homes") != homes_made
    else:
        remake = frames is None and (out / "homes").is_dir()
    # Until the homes are made, demo.json says they are unknown (an interrupted run remakes).
    write_text(out / "demo.json", json.dumps({"homes": None}, indent=2))
    # The report is written last: an earlier one goes now, so that a demo stopped half-way
    # (even by a hard kill) leaves no report describing outputs it has replaced.
    (out / "report.md").unlink(missing_ok=True)
    start = time.perf_counter()
    homes = []
    for home_seed in home_seeds(seed):
        path = out / "homes" / f"home-{home_seed}"
        kept = not remake and _made_so(path, frames=frames, width=width, height=height)
        generate_home(path, seed=home_seed, rooms=DEMO_ROOMS, frames=frames, width=width,
                      height=height, remake=remake)
        homes.append(path)
        log(f"home {path} ({'kept from an earlier demo' if kept else 'made'}, "
            f"{time.perf_counter() - start:.0f} s)")
    write_text(out / "demo.json", json.dumps({"homes": homes_made, "particles": particles,
                                              "seed": seed}, indent=2))
    train, test = homes[:-1], homes[-1]
    bundle = train_model(train, kind="centrist3", every=3, replicates=100, rng=seed)
    bundle.save(out / "model")
    log(f"trained {bundle.places.n_labels} places on {len(train)} homes "
        f"({time.perf_counter() - start:.0f} s)")
    sections = [("What was run", _commands(out, train, test, particles, seed,
                                           homes_made))]
    runs = [("supervised", {"bundle": bundle, "model_path": str(out / "model"),
                            "replicates": 100, "keep_new_places": False}),
            # Unsupervised, the places found are kept and learn their revisits (the
            # defaults): a revisit of a room gets its label.
            ("unsupervised", {"unsupervised": True, "replicates": 50})]
    for name, options in runs:
        run_dir = out / f"run-{name}"
        run_sequence(test, run_dir, particles=particles, seed=seed, overwrite=True,
                     **options)
        log(f"ran PLISS {name} ({time.perf_counter() - start:.0f} s)")
        map_dir = out / f"map-{name}"
        # Categorization maps the trained categories only (discovered labels are "transition").
        _label_map(test, run_dir, map_dir,
                   [f"{NEW_PLACE_PREFIX}*"] if name == "supervised" else [])
        body, _ = run_section(test, run_dir, out, map_dir=map_dir, name=name)
        sections.append((f"PLISS {name} on the test home", body))
        log(f"evaluated {name} ({time.perf_counter() - start:.0f} s)")
    path = write_report(out, sections, title="PLISS demo: synthetic homes")
    log(f"wrote {path} ({time.perf_counter() - start:.0f} s)")
    return path


def _label_map(sequence_path: Path, run_dir: Path, map_dir: Path, dropped) -> None:
    from pliss.cli import main

    drops = [arg for name in dropped for arg in ("--drop-label", name)]
    status = main(["map", str(sequence_path), str(run_dir), "--out", str(map_dir), *drops])
    if status != 0:
        raise PlissInputError("pliss map failed", source=str(map_dir))


def _commands(out: Path, train, test, particles: int, seed: int, homes_made: dict) -> str:
    names = " ".join(str(p) for p in train)
    seeds = home_seeds(seed)
    frames = homes_made["frames"]
    return "\n".join([
        "```",
        f"simworld generate --rooms {DEMO_ROOMS} --seed S --frame-rate {DEMO_FRAME_RATE} "
        f"--width {homes_made['width']} --height {homes_made['height']} "
        + (f"--frames {frames} " if frames else "")
        + f"--out {out / 'homes'}/home-S        # S in " + ", ".join(map(str, seeds)),
        f"pliss train {names} --features centrist3 --every 3 --replicates 100 --seed {seed} "
        f"--out {out / 'model'}",
        f"pliss run {test} --model {out / 'model'} --particles {particles} "
        f"--replicates 100 --seed {seed} --forget-new-places "
        f"--out {out / 'run-supervised'}",
        f"pliss run {test} --unsupervised --particles {particles} --replicates 50 "
        f"--seed {seed} "
        f"--out {out / 'run-unsupervised'}",
        f"pliss map {test} {out / 'run-supervised'} --drop-label 'new-*' "
        f"--out {out / 'map-supervised'}",
        f"pliss map {test} {out / 'run-unsupervised'} --out {out / 'map-unsupervised'}",
        f"pliss eval {test} RUN MAPDIR --json   # each run with its map",
        "```",
        "",
        f"Training homes: {', '.join(p.name for p in train)}; test home: {test.name}. "
        "Features: CENTRIST 3x3, two-level spatial pyramid (1,024 bins).",
    ])
