"""auvsim: modelling, simulation and control of underactuated AUVs."""

from .errors import ConfigError, ConfigTypeError, SingularMatrixError
from .model import (
    Plant,
    coriolis_damping_forces,
    coriolis_matrix,
    damping_matrix,
    mass_matrix,
    nu_dot,
    rhs,
    rotation_matrix,
)
from .partition import Partition, partition
from .state import DOF, STATE_NAMES
from .vehicle import Vehicle, load_vehicle, vehicle_presets, vehicle_to_toml

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "ConfigTypeError",
    "SingularMatrixError",
    "Plant",
    "coriolis_damping_forces",
    "coriolis_matrix",
    "damping_matrix",
    "mass_matrix",
    "nu_dot",
    "rhs",
    "rotation_matrix",
    "Partition",
    "partition",
    "DOF",
    "STATE_NAMES",
    "Vehicle",
    "load_vehicle",
    "vehicle_presets",
    "vehicle_to_toml",
]
