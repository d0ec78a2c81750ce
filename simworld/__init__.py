"""simworld: synthetic homes with labelled rooms and exact ground truth, written as Sequences.

A :class:`~simworld.home.Home` comes from a seed (:func:`simworld.generate.generate_home`), a
scene file (:func:`simworld.scene.load_scene`) or a real floor plan
(:func:`simworld.floorplans.load_plan`); a tour through it
(:func:`simworld.trajectory.make_trajectory`) and the sensors along it are written as a Sequence
by :func:`simworld.sequence_writer.write_sequence`. ``simworld generate`` does all of it.

Examples
--------
>>> import tempfile, os, shutil
>>> from simworld.generate import generate_home
>>> from simworld.trajectory import make_trajectory
>>> from simworld.sequence_writer import write_sequence
>>> from pliss.io import Sequence
>>> home = generate_home(5, rng=0)
>>> run = make_trajectory(home, 50, rng=0)
>>> out = os.path.join(tempfile.mkdtemp(), "seq")
>>> write_sequence(home, run, out, rng=0)
>>> Sequence(out).scans.shape
(50, 360)
>>> shutil.rmtree(os.path.dirname(out))
"""

from importlib import import_module

__all__ = ["Home", "generate_home", "load_plan", "load_scene", "make_trajectory",
           "write_sequence"]

_HOMES = {"Home": "simworld.home", "generate_home": "simworld.generate",
          "load_plan": "simworld.floorplans", "load_scene": "simworld.scene",
          "make_trajectory": "simworld.trajectory", "write_sequence": "simworld.sequence_writer"}


def __getattr__(name: str):
    # Imported on first use: `import simworld` stays light (no geometry or GL libraries).
    if name in _HOMES:
        return getattr(import_module(_HOMES[name]), name)
    raise AttributeError(f"module 'simworld' has no attribute {name!r}")
