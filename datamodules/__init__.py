"""Data layer: the DroNet/HDIN layout reader, frame cache, sequence windows and batch sampling."""

from .datamodule import NavigationDataModule, simulator_options
from .frame_cache import FrameCache, open_frame_cache
from .layout import Trajectory, read_experiment, read_split
from .preprocess import Preprocess, data_preprocess
from .sampling import SeededBatchSampler
from .scored_frames import frames_record
from .windows import SequenceDataset, collate

__all__ = [
    "FrameCache",
    "NavigationDataModule",
    "Preprocess",
    "SeededBatchSampler",
    "SequenceDataset",
    "Trajectory",
    "collate",
    "data_preprocess",
    "frames_record",
    "open_frame_cache",
    "read_experiment",
    "read_split",
    "simulator_options",
]
