"""auvsim: modelling, simulation and control of underactuated AUVs."""

from auvsim.analysis.check import CheckReport, Finding, check_vehicle
from auvsim.core.errors import (
    ConfigError,
    ConfigTypeError,
    EngineFallbackWarning,
    KernelBuildError,
    SingularMatrixError,
)
from auvsim.vehicles.linearize import Linearization, jacobians, linearize, steady_surge_trim, trim
from auvsim.interop import to_control  # imports python-control only when called
from auvsim.vehicles.model import (
    Plant,
    coriolis_damping_forces,
    coriolis_matrix,
    damping_matrix,
    mass_matrix,
    nu_dot,
    rhs,
    rotation_matrix,
)
from auvsim.vehicles.paper import PaperPlantOutput, paper_plant
from auvsim.vehicles.partition import Partition, partition
from auvsim.vehicles.rigid_body import RollPitchCoefficients, rigid_body_forces, roll_pitch_coefficients, roll_pitch_rates
from auvsim.vehicles.state import DOF, STATE_NAMES
from auvsim.guidance.trajectories import (
    TRAJECTORIES,
    CircleTrajectory,
    FigureEightTrajectory,
    HelixTrajectory,
    LineTrajectory,
    Trajectory,
    WaypointTrajectory,
    trajectory_from_dict,
)
from auvsim.vehicles.parameters import Vehicle, load_vehicle, vehicle_presets, vehicle_to_toml
from auvsim.vehicles.body6 import Vehicle6, load_vehicle6, vehicle6_presets
from auvsim.vehicles.model6 import model6, rhs6
from auvsim.simulation.six_dof import LinearFeedback6, Run6, simulate6, simulate6_batch
from auvsim.control import CONTROLLERS, Reference
from auvsim.simulation.scenario import Scenario
from auvsim.simulation.scenario_file import load_scenario, scenario_presets, scenario_to_toml
from auvsim.simulation.result import SimulationResult
from auvsim.simulation.simulator import simulate

__version__ = "0.1.0"


def __getattr__(name):
    # simulate_batch lives with the compiled kernel; importing it loads Numba, so only on first use
    if name == "simulate_batch":
        from auvsim.simulation.simulator import simulate_batch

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
    "KernelBuildError",
    "EngineFallbackWarning",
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
    "Vehicle6",
    "load_vehicle6",
    "vehicle6_presets",
    "model6",
    "rhs6",
    "LinearFeedback6",
    "Run6",
    "simulate6",
    "simulate6_batch",
]
