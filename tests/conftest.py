"""Shared fixtures: models are loaded once per session (loading meshes is the slow part)."""

from __future__ import annotations

import numpy as np
import pytest

from smcvel_pin import RobotModel, load_robot


@pytest.fixture(scope="session")
def arm() -> RobotModel:
    return load_robot("paper")


@pytest.fixture(scope="session")
def ur5() -> RobotModel:
    return load_robot("ur5")


@pytest.fixture(scope="session")
def panda() -> RobotModel:
    return load_robot("panda")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)
