"""Shared fixtures of the test suite: the shipped vehicle, test vehicles, hypothesis settings."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from auvkit.model import Vehicle, load_vehicle

# The first call of a compiled kernel loads (or builds) its cache: no per-example deadline.
settings.register_profile(
    "auvkit", deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("auvkit")


@pytest.fixture(scope="session")
def bandara() -> Vehicle:
    """The paper's vehicle, all model terms on."""
    return load_vehicle("bandara")


def random_spd(rng: np.random.Generator, n: int, scale: float = 1.0, cond: float = 50.0) -> np.ndarray:
    """A random symmetric positive definite n x n matrix with condition number <= cond."""
    q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    ev = scale * np.exp(rng.uniform(0.0, np.log(cond), size=n))
    return (q * ev) @ q.T


def offset_vehicle(base: Vehicle, rng: np.random.Generator) -> Vehicle:
    """``base`` with a general r_G, r_B, a full inertia tensor, a full symmetric M_A and W != B."""
    inertia = random_spd(rng, 3, 0.2, 3.0)  # principal moments within 3x: a physical tensor
    added = random_spd(rng, 6, 5.0, 20.0)
    return dataclasses.replace(
        base,
        r_g=rng.uniform(-0.05, 0.05, 3),
        r_b=rng.uniform(-0.05, 0.05, 3),
        inertia_cg=inertia,
        added_mass=added,
        buoyancy=base.weight * rng.uniform(0.9, 1.1),
    )


@pytest.fixture()
def rng() -> np.random.Generator:
    """A seeded generator (deterministic tests)."""
    return np.random.default_rng(20261213)
