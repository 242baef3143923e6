"""Training runs: the stages of a system fitted in order, resumably (`stages`), DAgger rounds
(`dagger`), the simulator worlds behind the data (`sim_data`), loggers and console."""

from mulvprl.training.dagger import DaggerOptions
from mulvprl.training.run import optimized_value, train_run
from mulvprl.training.sim_data import FlightValidationOptions
from mulvprl.training.stages import train_stages

__all__ = [
    "DaggerOptions",
    "FlightValidationOptions",
    "optimized_value",
    "train_run",
    "train_stages",
]
