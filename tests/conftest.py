import pytest

from ridelab.models import driver_seat_half_car
from ridelab.params import paper_parameters


@pytest.fixture(scope="session")
def params():
    """The seed paper's preset (Tables 1-3, class B, 20 m/s)."""
    return paper_parameters()


@pytest.fixture(scope="session")
def plant(params):
    """The 22-state minimal 9-DOF plant with the Padé rear delay (the paper's)."""
    return driver_seat_half_car(params, rear_delay="pade")
