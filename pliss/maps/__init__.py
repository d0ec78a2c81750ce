"""Label a metric map from what the camera viewed (the map-labeling paper, Sec. IV-V).

viewed-area polygon (laser ray-trace or visual-SLAM trapezium) -> exact fractional grid
accumulation -> 4-neighbour CRF solved by alpha-expansion graph cuts. The whole pipeline is
:func:`label_map`; :func:`write_outputs` writes its result as a MAPDIR.
:func:`oracle_distributions` gives the ground truth's distributions (the map perfect labels
make), :func:`drop_labels` leaves labels out of distributions.
"""

from pliss.maps.accumulate import Accumulation, GridAccumulator, check_distributions
from pliss.maps.alpha_expansion import ExpansionResult, alpha_expansion
from pliss.maps.baseline import spread_to_nearest, trajectory_baseline
from pliss.maps.coverage import Coverage, polygon_coverage
from pliss.maps.crf import GridEnergy, build_energy, check_adjacency, potts, read_adjacency
from pliss.maps.distributions import drop_labels, oracle_distributions
from pliss.maps.label_map import MapLabeling, grid_accuracy, label_map
from pliss.maps.outputs import write_outputs
from pliss.maps.viewed_laser import LaserViewedArea, raycast, smooth_ranges
from pliss.maps.viewed_vslam import FeatureFanViewedArea, TrapeziumViewedArea

__all__ = [
    "Accumulation", "Coverage", "ExpansionResult", "FeatureFanViewedArea", "GridAccumulator",
    "GridEnergy", "LaserViewedArea", "MapLabeling", "TrapeziumViewedArea", "alpha_expansion",
    "build_energy",
    "check_adjacency", "check_distributions", "drop_labels", "grid_accuracy", "label_map",
    "oracle_distributions", "polygon_coverage",
    "potts", "raycast", "read_adjacency", "smooth_ranges", "spread_to_nearest",
    "trajectory_baseline",
    "write_outputs",
]
