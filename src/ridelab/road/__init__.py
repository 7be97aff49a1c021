"""Road: ISO 8608 roughness, the shaping filter, the rear-wheel delay, profiles."""

from .delay import pade2
from .iso8608 import (class_roughness_m3, cutoff_rad_s, iso8608_displacement_psd, rear_delay_s,
                      road_displacement_psd_one_sided, shaping_gain)

__all__ = ["pade2", "class_roughness_m3", "cutoff_rad_s", "iso8608_displacement_psd",
           "rear_delay_s", "road_displacement_psd_one_sided", "shaping_gain"]

# Deterministic profiles, measured-profile import, deterministic-road response.
from .measured import (ACCEPTED_COLUMNS, OUTSIDE_MODES, MeasuredProfile, example_profile_path,
                       load_profile_csv, profile_from_samples, save_profile_csv)
from .profiles import (CosineBump, CosinePothole, ProfileSum, RoadProfile, SineProfile, bump,
                       pothole, sine)
from .response import (ROAD_ELEVATION_INPUTS, RoadResponse, deterministic_road_response,
                       road_input_plant)

__all__ += ["RoadProfile", "CosineBump", "CosinePothole", "SineProfile", "ProfileSum", "bump",
            "pothole", "sine", "MeasuredProfile", "load_profile_csv", "save_profile_csv",
            "profile_from_samples", "example_profile_path", "ACCEPTED_COLUMNS",
            "OUTSIDE_MODES", "ROAD_ELEVATION_INPUTS", "RoadResponse",
            "deterministic_road_response", "road_input_plant"]

# Random road at both wheels (exact OU sampling, exact or Padé rear delay).
from .random_road import RandomRoad, random_road, road_system

__all__ += ["RandomRoad", "random_road", "road_system"]
