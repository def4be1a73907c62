"""auvsim: modelling, simulation and control of underactuated AUVs."""

from .check import CheckReport, Finding, check_vehicle
from .errors import ConfigError, ConfigTypeError, SingularMatrixError
from .linearize import Linearization, jacobians, linearize, steady_surge_trim, trim
from .interop import to_control  # imports python-control only when called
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
from .paper import PaperPlantOutput, paper_plant
from .partition import Partition, partition
from .rigid_body import RollPitchCoefficients, rigid_body_forces, roll_pitch_coefficients, roll_pitch_rates
from .state import DOF, STATE_NAMES
from .trajectories import (
    TRAJECTORIES,
    CircleTrajectory,
    FigureEightTrajectory,
    HelixTrajectory,
    LineTrajectory,
    Trajectory,
    WaypointTrajectory,
    trajectory_from_dict,
)
from .vehicle import Vehicle, load_vehicle, vehicle_presets, vehicle_to_toml
from .controllers import CONTROLLERS, Reference
from .scenario import Scenario, load_scenario, scenario_presets, scenario_to_toml
from .result import SimulationResult
from .simulator import simulate

__version__ = "0.1.0"


def __getattr__(name):
    # simulate_batch lives with the compiled kernel; importing it loads Numba, so only on first use
    if name == "simulate_batch":
        from .fast import simulate_batch

        return simulate_batch
    raise AttributeError(f"module 'auvsim' has no attribute {name!r}")

__all__ = [
    "CONTROLLERS",
    "Reference",
    "Scenario",
    "load_scenario",
    "scenario_presets",
    "scenario_to_toml",
    "SimulationResult",
    "simulate",
    "simulate_batch",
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
    "PaperPlantOutput",
    "paper_plant",
    "RollPitchCoefficients",
    "rigid_body_forces",
    "roll_pitch_coefficients",
    "roll_pitch_rates",
    "DOF",
    "STATE_NAMES",
    "Vehicle",
    "load_vehicle",
    "vehicle_presets",
    "vehicle_to_toml",
    "CheckReport",
    "Finding",
    "check_vehicle",
    "Linearization",
    "jacobians",
    "linearize",
    "to_control",
    "steady_surge_trim",
    "trim",
    "Trajectory",
    "TRAJECTORIES",
    "trajectory_from_dict",
    "CircleTrajectory",
    "HelixTrajectory",
    "FigureEightTrajectory",
    "LineTrajectory",
    "WaypointTrajectory",
]
