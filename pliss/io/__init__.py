"""On-disk formats: the Sequence folder, map_server maps, atomic writes, recording readers."""

from pliss.io.mapserver import GridGeometry, OccupancyMap, read_map, write_map
from pliss.io.sequence import (
    CameraInfo,
    FeatureMap,
    LabelGrid,
    LaserInfo,
    Mount,
    Sequence,
    SequenceWriter,
)

__all__ = [
    "CameraInfo", "FeatureMap", "GridGeometry", "LabelGrid", "LaserInfo", "Mount",
    "OccupancyMap", "Sequence", "SequenceWriter", "read_map", "write_map",
]
