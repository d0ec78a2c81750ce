"""Metrics against ground truth."""

from pliss.eval.changepoints import (
    ChangepointMatch,
    covering,
    detection_delays,
    f1_score,
    match_changepoints,
    true_positives,
)

__all__ = ["ChangepointMatch", "covering", "detection_delays", "f1_score", "match_changepoints",
           "true_positives"]
