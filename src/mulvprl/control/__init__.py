"""Flying a trained policy: Algorithm 2, streaming inference, simulator flights, video, drones."""

from mulvprl.control.controller import Command, Controller, ControllerParams
from mulvprl.control.drone import STOP, DroneDriver, run_drone
from mulvprl.control.flight import (
    OUTCOMES,
    ExpertReference,
    FlightLimits,
    FlightRecord,
    Pilot,
    PolicyPilot,
    StraightReference,
    fly,
)
from mulvprl.control.policies import LoadedPolicy, TrainedModel, flying_policy, policy_from_trained
from mulvprl.control.recording import VideoWriter, annotate_frame, draw_flight
from mulvprl.control.streaming import (
    WARMUPS,
    BatchPolicy,
    CombinedPolicy,
    Policy,
    Prediction,
    StreamingPolicy,
    verified_stream_parts,
)
from mulvprl.control.video import VideoStep, read_frames, run_on_frames, write_predictions_csv

__all__ = [
    "OUTCOMES",
    "STOP",
    "WARMUPS",
    "BatchPolicy",
    "CombinedPolicy",
    "Command",
    "Controller",
    "ControllerParams",
    "DroneDriver",
    "ExpertReference",
    "FlightLimits",
    "FlightRecord",
    "LoadedPolicy",
    "Pilot",
    "Policy",
    "PolicyPilot",
    "Prediction",
    "StraightReference",
    "StreamingPolicy",
    "TrainedModel",
    "VideoStep",
    "VideoWriter",
    "annotate_frame",
    "draw_flight",
    "fly",
    "flying_policy",
    "policy_from_trained",
    "read_frames",
    "run_drone",
    "run_on_frames",
    "verified_stream_parts",
    "write_predictions_csv",
]
