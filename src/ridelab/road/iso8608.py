"""ISO 8608 road roughness and the filtered-white-noise road of the seed paper (eqs 26-34).

Convention (checked against the paper's passive column, see docs/theory.md): the road
elevation obeys  dx0/dt = -2*pi*f0*x0 + 2*pi*n0*sqrt(Gd(n0)*v) * w(t)  (eq 32) with w(t)
continuous white noise of *unit intensity*, E[w(t) w(s)] = delta(t - s). Its one-sided
temporal PSD is  G(f) = 2 * g^2 / ((2*pi*f)^2 + (2*pi*f0)^2),  i.e. for f >> f0 twice the
ISO 8608 value Gd(n0) * n0^2 * v / f^2. In a discrete simulation w_k ~ N(0, 1/dt), not N(0, 1).
"""

from __future__ import annotations

import math

import numpy as np

from ..params.types import ISO8608_CLASSES, Road


def class_roughness_m3(iso_class: str) -> float:
    """Geometric-mean Gd(n0) of an ISO 8608 class at n0 = 0.1 cycles/m [m^3]."""
    return Road(iso_class=iso_class).roughness_m3


def iso8608_displacement_psd(n_cycles_per_m, iso_class: str = "B", n0: float = 0.1,
                             waviness: float = 2.0) -> np.ndarray:
    """ISO 8608 spatial displacement PSD Gd(n) = Gd(n0) (n/n0)^-W [m^3] (eq 26)."""
    n = np.asarray(n_cycles_per_m, dtype=float)
    return class_roughness_m3(iso_class) * (n / n0) ** (-waviness)


def shaping_gain(road: Road) -> float:
    """g = 2*pi*n0*sqrt(Gd(n0)*v), the white-noise gain of eq (32) [m/s per sqrt(1/s)]."""
    return 2.0 * math.pi * road.reference_spatial_frequency_cycles_per_m * math.sqrt(
        road.roughness_m3 * road.speed_m_s)


def cutoff_rad_s(road: Road) -> float:
    """omega_0 = 2*pi*f0 (eq 31)."""
    return 2.0 * math.pi * road.cutoff_frequency_hz


def road_displacement_psd_one_sided(road: Road, f_hz) -> np.ndarray:
    """One-sided temporal PSD of the model road elevation [m^2/Hz] (unit-intensity w)."""
    w = 2.0 * math.pi * np.asarray(f_hz, dtype=float)
    return 2.0 * shaping_gain(road) ** 2 / (w ** 2 + cutoff_rad_s(road) ** 2)


def rear_delay_s(road: Road, wheelbase_m: float) -> float:
    """Delta t = (a + b) / v (eq 37)."""
    return wheelbase_m / road.speed_m_s


__all__ = ["ISO8608_CLASSES", "class_roughness_m3", "iso8608_displacement_psd", "shaping_gain",
           "cutoff_rad_s", "road_displacement_psd_one_sided", "rear_delay_s"]
