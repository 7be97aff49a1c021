"""Road: ISO 8608 roughness, the shaping filter, the rear-wheel delay, profiles."""

from .delay import pade2
from .iso8608 import (class_roughness_m3, cutoff_rad_s, iso8608_displacement_psd, rear_delay_s,
                      road_displacement_psd_one_sided, shaping_gain)

__all__ = ["pade2", "class_roughness_m3", "cutoff_rad_s", "iso8608_displacement_psd",
           "rear_delay_s", "road_displacement_psd_one_sided", "shaping_gain"]
