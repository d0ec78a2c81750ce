"""The whole job from images to results: model bundles, training, the online run, the demo.

- :class:`ModelBundle` (:mod:`pliss.pipeline.bundle`): feature kind, pyramid levels, codebook
  and place models saved together in one folder.
- :func:`train_model` (:mod:`pliss.pipeline.training`): a bundle from labeled Sequences or
  folders of images per category.
- :func:`run_sequence` (:mod:`pliss.pipeline.online`): PLISS online over a Sequence, writing a
  RUN folder as it goes, resumable.
"""

from pliss.pipeline.bundle import ModelBundle
from pliss.pipeline.online import run_sequence
from pliss.pipeline.training import train_model

__all__ = ["ModelBundle", "run_sequence", "train_model"]
