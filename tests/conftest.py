import numpy as np
import pytest

import offshore_crane as oc


@pytest.fixture
def params() -> oc.CraneParams:
    return oc.CraneParams()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


def random_states(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random q, qd and ship motion rows over the range a crane on a ship sees (and more)."""
    lo = np.array([-5, -5, 2, -0.6, -0.6])
    hi = np.array([5, 5, 15, 0.6, 0.6])
    q = rng.uniform(lo, hi, size=(n, 5))
    qd = rng.uniform(-1, 1, size=(n, 5))
    ship = rng.uniform(-0.5, 0.5, size=(n, 9))
    return q, qd, ship
