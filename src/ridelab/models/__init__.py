"""Models: the named state-space type and the vehicle builders."""

from . import signals
from .paper_form import (PAPER_STATE_NAMES, gain_to_paper_layout, minimal_to_paper, paper_form,
                         paper_to_minimal)
from .statespace import NamedStateSpace
from .vehicle import driver_seat_half_car, half_car, mechanics

__all__ = ["NamedStateSpace", "driver_seat_half_car", "half_car", "mechanics", "paper_form",
           "minimal_to_paper", "paper_to_minimal", "gain_to_paper_layout", "PAPER_STATE_NAMES",
           "signals"]
