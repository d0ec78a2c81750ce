"""Metrics against ground truth."""

from pliss.eval.changepoints import (
    ChangepointMatch,
    covering,
    detection_delays,
    f1_score,
    match_changepoints,
    true_positives,
)
from pliss.eval.labels import (
    Clustering,
    Matching,
    clustering,
    frame_accuracy,
    hungarian_matching,
    per_category_accuracy,
)

__all__ = ["ChangepointMatch", "Clustering", "Matching", "clustering", "covering",
           "detection_delays", "f1_score", "frame_accuracy", "hungarian_matching",
           "match_changepoints", "per_category_accuracy", "true_positives"]
