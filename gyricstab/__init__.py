"""gyricstab: attitude stability of tether-stabilized orbiting antennas.

The package builds the linearized model M q'' + (G + D) q' + (K + C + g) q = 0 of a rigid
antenna body anchored nadir-pointing by two tethered end masses (Gates, Eq. 54), verifies it
against the nonlinear equations of motion, and applies the stability theorems of stationary
damped gyric systems to it.
"""

from . import errors
from .analysis.boundary import boundary
from .analysis.confirm import ConfirmReport, confirm
from .analysis.equilibrium import Equilibrium, design_lengths, equilibrium
from .analysis.floquet import FloquetReport, floquet
from .analysis.linearize import LinearizedSystem, linearize
from .analysis.margins import MarginsReport, margins
from .analysis.periodic import periodic_motion
from .analysis.simresult import SimulationResult
from .analysis.simulate import simulate
from .analysis.statespace import StateSpaceModel, to_control, to_statespace
from .analysis.sweep import sweep
from .analysis.sweepio import read_sweep
from .core.dynamics import EquationsOfMotion
from .model.io import load_system
from .model.presets import plate_antenna
from .model.spec import Axis, load_sweep
from .model.system import Orbit, PointMass, RigidBody, Tether, TetheredSystem
from .theory.gyric import GyricSystem
from .theory.modes import Mode
from .theory.stability import (
    StabilityReport,
    StabilityWarning,
    assess,
    inertia,
    is_positive_definite,
)

__version__ = "0.1.0"

__all__ = [
    "Axis",
    "ConfirmReport",
    "EquationsOfMotion",
    "Equilibrium",
    "FloquetReport",
    "GyricSystem",
    "LinearizedSystem",
    "MarginsReport",
    "Mode",
    "Orbit",
    "PointMass",
    "RigidBody",
    "SimulationResult",
    "StabilityReport",
    "StabilityWarning",
    "StateSpaceModel",
    "Tether",
    "TetheredSystem",
    "__version__",
    "assess",
    "boundary",
    "confirm",
    "design_lengths",
    "equilibrium",
    "errors",
    "floquet",
    "inertia",
    "is_positive_definite",
    "linearize",
    "load_sweep",
    "load_system",
    "margins",
    "periodic_motion",
    "plate_antenna",
    "read_sweep",
    "simulate",
    "sweep",
    "to_control",
    "to_statespace",
]
