"""Metrics: RMS/mean/crest factor/VDV, PSD (periodogram, Welch, exact model PSD) and the
ISO 2631-1 weighting and comfort evaluation."""

from .basic import crest_factor, mean, rms, vdv, window_mask, windowed, windowed_mean, windowed_rms
from .iso2631 import (COMFORT_AGGREGATION, COMFORT_BANDS, CREST_FACTOR_LIMIT,
                      K_PITCH_COMFORT_M_PER_RAD, VDV_RATIO_LIMIT, WEIGHTINGS, comfort_reaction, comfort_summary,
                      dense_frequency_grid_hz, evaluate_weighted_series, frequency_weight_series,
                      vector_total, weighted_rms_exact, weighted_rms_from_psd, weighting_factor,
                      weighting_response, weighting_state_space)
from .spectra import exact_output_psd, frequency_response, periodogram_psd, welch_psd

__all__ = ["rms", "mean", "window_mask", "windowed", "windowed_rms", "windowed_mean",
           "crest_factor", "vdv", "periodogram_psd", "welch_psd", "frequency_response",
           "exact_output_psd", "WEIGHTINGS", "weighting_factor", "weighting_response",
           "weighting_state_space", "weighted_rms_from_psd", "dense_frequency_grid_hz",
           "weighted_rms_exact", "vector_total", "K_PITCH_COMFORT_M_PER_RAD", "COMFORT_BANDS",
           "comfort_reaction", "frequency_weight_series", "evaluate_weighted_series",
           "CREST_FACTOR_LIMIT", "VDV_RATIO_LIMIT", "COMFORT_AGGREGATION", "comfort_summary"]
