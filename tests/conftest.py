import os

os.environ.setdefault("MPLBACKEND", "Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

settings.register_profile("suspopt", max_examples=30, deadline=None)
settings.load_profile("suspopt")


@pytest.fixture(scope="session")
def car():
    import suspopt as so

    return so.reference_car()


@pytest.fixture(scope="session")
def front(car):
    return car.corner("front")


@pytest.fixture(scope="session")
def report_grid():
    import suspopt as so

    return so.FrequencyGrid.uniform(0.1, 50.0, 0.01)


@pytest.fixture(scope="session")
def task2_road():
    import suspopt as so

    return so.PowerLawRoad(severity=10e-6, waviness=2.5)


@pytest.fixture(scope="session")
def route():
    import suspopt as so

    return so.reference_route()


def kmh(v):
    return np.asarray(v) / 3.6
