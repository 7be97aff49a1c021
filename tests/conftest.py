import pytest

from ridelab.params import paper_parameters


@pytest.fixture(scope="session")
def params():
    return paper_parameters()
