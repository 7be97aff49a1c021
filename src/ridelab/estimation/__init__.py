"""State estimation (seed paper Section 4): the discrete estimation model, the linear Kalman
filter, the Sage-Husa adaptive Kalman filter, noise scenarios, the paper's Tables 5-7 over
seeds, and control from the estimate."""

from .adaptive import SageHusaFilter
from .kalman import FilterResult, KalmanFilter, steady_state_gain
from .model import (EstimationModel, closed_loop_model, input_model, process_noise_comparison,
                    simulate_truth)
from .sensors import SensorGrade, grade_names, sensor_grade

__all__ = ["EstimationModel", "closed_loop_model", "input_model", "process_noise_comparison",
           "simulate_truth", "KalmanFilter", "SageHusaFilter", "FilterResult",
           "steady_state_gain", "SensorGrade", "sensor_grade", "grade_names"]
