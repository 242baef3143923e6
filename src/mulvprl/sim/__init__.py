"""The built-in indoor flight simulator (numpy + OpenCV): worlds, camera, expert, recorder, and
the held-out flight suite."""

from mulvprl.sim.camera import BASE_NOISE_STD, Camera, CameraOptions
from mulvprl.sim.dynamics import (
    BODY_RADIUS,
    CAMERA_RATE_HZ,
    MAX_YAW_RATE,
    DroneState,
    DynamicsParams,
    Pose,
    step_dynamics,
)
from mulvprl.sim.expert import ExpertPilot
from mulvprl.sim.flights import (
    COLLISION_THRESHOLD,
    CollisionRule,
    Flight,
    collision_label,
    distance_ahead,
    fly_collision,
    fly_free_view,
    fly_recovery,
    fly_steering,
)
from mulvprl.sim.layout import Layout
from mulvprl.sim.options import (
    LEGACY_OPTIONS,
    RECORDING_FILE,
    Randomise,
    RecorderOptions,
    check_recording,
)
from mulvprl.sim.recorder import (
    SCALES,
    DatasetSummary,
    SplitSummary,
    dataset_worlds,
    record_dataset,
)
from mulvprl.sim.suite import (
    ARRIVAL,
    EXPLORATION,
    SUITES,
    SuiteWorld,
    dataset_fingerprints,
    flight_suite,
    geometry_fingerprint,
    suite_manifest,
)
from mulvprl.sim.textures import Lighting
from mulvprl.sim.world import World
from mulvprl.sim.worlds import NAMED_WORLDS, ROUTE, WORLD_KINDS, generate_world, named_world

__all__ = [
    "ARRIVAL",
    "BASE_NOISE_STD",
    "BODY_RADIUS",
    "CAMERA_RATE_HZ",
    "COLLISION_THRESHOLD",
    "EXPLORATION",
    "LEGACY_OPTIONS",
    "MAX_YAW_RATE",
    "NAMED_WORLDS",
    "RECORDING_FILE",
    "ROUTE",
    "SCALES",
    "SUITES",
    "WORLD_KINDS",
    "Camera",
    "CameraOptions",
    "CollisionRule",
    "DatasetSummary",
    "DroneState",
    "DynamicsParams",
    "ExpertPilot",
    "Flight",
    "Layout",
    "Lighting",
    "Pose",
    "Randomise",
    "RecorderOptions",
    "SplitSummary",
    "SuiteWorld",
    "World",
    "check_recording",
    "collision_label",
    "dataset_fingerprints",
    "dataset_worlds",
    "distance_ahead",
    "flight_suite",
    "fly_collision",
    "fly_free_view",
    "fly_recovery",
    "fly_steering",
    "generate_world",
    "geometry_fingerprint",
    "named_world",
    "record_dataset",
    "step_dynamics",
    "suite_manifest",
]
