"""Time-domain simulation over seeds: ZOH discretisation, the vectorised engine, results."""

from .discretize import (DiscreteStateSpace, covariance_factor, discretize, van_loan_covariance,
                         zoh_matrices)
from .engine import SimulationInterrupted, SimulationProgress, simulate
from .results import SimulationResult

__all__ = ["SimulationInterrupted", "DiscreteStateSpace", "discretize", "zoh_matrices", "van_loan_covariance",
           "covariance_factor", "simulate", "SimulationProgress", "SimulationResult"]
