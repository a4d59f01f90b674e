"""Human-in-the-loop simulation: the coupled MuJoCo plant, human models, sensors, trajectories.

The loop runs in C++ (exoctl._core.sim) and drives the core's controllers; see plant.py.
"""

from exoctl.sim.log import Log
from exoctl.sim.plant import (
    CouplingConfig,
    HumanConfig,
    PlaneConfig,
    Plant,
    PlantConfig,
    SensorConfig,
    SimulationDiverged,
    TremorConfig,
)
from exoctl.sim.trajectories import back_and_forth, minimum_jerk, sinusoidal_force

__all__ = [
    "CouplingConfig",
    "HumanConfig",
    "Log",
    "PlaneConfig",
    "Plant",
    "PlantConfig",
    "SensorConfig",
    "SimulationDiverged",
    "TremorConfig",
    "back_and_forth",
    "minimum_jerk",
    "sinusoidal_force",
]
