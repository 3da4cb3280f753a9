"""Shared fixtures and the tolerances of the test suite, named once."""
from __future__ import annotations

import numpy as np
import pytest

import slipguard
from slipguard.vehicles.config import VEHICLES_DIR

# Closed form vs Clarabel: relative per component, plus an absolute floor per component.
QP_RTOL = 1e-6
# Lie derivatives vs central finite differences of the numpy model.
FD_RTOL = 1e-5

PAPER_VEHICLE = VEHICLES_DIR / "marty-paper.toml"


@pytest.fixture(scope="session")
def default_filter():
    """The default vehicle file's filter (vehicles/marty.toml: the look-ahead method)."""
    return slipguard.SafetyFilter()


@pytest.fixture(scope="session")
def bounded_filter():
    """The one-step ECBF filter on the same car (vehicles/marty-bounded.toml)."""
    f = slipguard.SafetyFilter.bounded()
    assert f.variant == "bounded"
    return f


@pytest.fixture(scope="session")
def paper_filter():
    from slipguard.bindings.library import committed

    return slipguard.SafetyFilter(committed("slipguard_paper_"))


@pytest.fixture(scope="session", params=["default", "bounded", "paper"])
def any_filter(request, default_filter, bounded_filter, paper_filter):
    """Every committed double build with a fixed ellipse: for checks that hold for any filter."""
    return {"default": default_filter, "bounded": bounded_filter,
            "paper": paper_filter}[request.param]


@pytest.fixture(scope="session", params=["bounded", "paper"])
def ecbf_filter(request, bounded_filter, paper_filter):
    """The one-step ECBF filters (h the ellipse's, L_f^2 h and L_gL_f h in its QP): for checks
    of that math, which the default look-ahead filter does not have (tests/test_backup.py has its
    own)."""
    return bounded_filter if request.param == "bounded" else paper_filter


def random_states(rng: np.random.Generator, n: int, f) -> np.ndarray:
    """States over the filter's valid range: half moderate, a quarter deep in sliding, a quarter
    with torque within 5 % of the rear friction limit."""
    v = f.vehicle
    L = v["lf"] + v["lr"]
    tau_limit = v["mu"] * v["m"] * v["g"] * v["lf"] / L * v["rw"]
    dmax = f.envelope["delta_max"]
    X = np.empty((n, 5))
    X[:, 0] = rng.uniform(-1.5, 1.5, n)
    X[:, 1] = rng.uniform(-1.2, 1.2, n)
    X[:, 2] = rng.uniform(2.0, 20.0, n)
    X[:, 3] = rng.uniform(-dmax, dmax, n)
    X[:, 4] = rng.uniform(-1500.0, 1500.0, n)
    q = n // 4
    X[:q, 0] = rng.uniform(-0.2, 0.2, q)  # mild: both tires gripping more often
    X[:q, 1] = rng.uniform(-0.05, 0.05, q)
    X[:q, 3] = rng.uniform(-0.05, 0.05, q)
    X[q:2 * q, 4] = tau_limit * rng.choice([-1, 1], q) * rng.uniform(0.95, 1.05, q)
    return X
