"""Actuator energy (eqs 71-72), multi-link geometry (eqs 60-62) and motor current (eqs 64-70)."""

from .actuator import (ForceConstantDerivation, MultiLinkGeometry, derive_force_constant,
                       drive_current_a)
from .power import (AXLES, PowerStatistics, force_row, instantaneous_power_w, mean_abs_product,
                    mean_product, power_per_sprung_mass_w_per_kg, power_statistics_from_series,
                    sprung_mass_kg, stationary_power, sws_rate_row)

__all__ = ["AXLES", "PowerStatistics", "mean_product", "mean_abs_product",
           "instantaneous_power_w", "power_statistics_from_series", "sws_rate_row", "force_row",
           "stationary_power", "sprung_mass_kg", "power_per_sprung_mass_w_per_kg",
           "MultiLinkGeometry", "drive_current_a", "ForceConstantDerivation",
           "derive_force_constant"]
