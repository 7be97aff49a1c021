"""Stationary analysis: covariance and RMS, frequency response and PSD, structure tests."""

from .covariance import (delayed_noise_covariance, lyapunov_covariance, output_covariance,
                         state_covariance, stationary_rms)

__all__ = ["lyapunov_covariance", "delayed_noise_covariance", "state_covariance",
           "output_covariance", "stationary_rms"]
