"""Shared fixtures: the default task, its initial grasp and a few plans computed once."""

from __future__ import annotations

import numpy as np
import pytest

import wag_gym as wg


@pytest.fixture(scope="session")
def ray_instance():
    """One local Ray instance with 2 CPUs for the session (started on first use, ~4 s)."""
    ray = pytest.importorskip("ray")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


@pytest.fixture(scope="session")
def task() -> wg.TaskParams:
    return wg.DEFAULT_TASK


@pytest.fixture(scope="session")
def grasp(task) -> wg.Grasp:
    return wg.initial_grasp(task)


@pytest.fixture(scope="session")
def rolling_plan(task, grasp) -> wg.PlanResult:
    """The default task's single all-rolling segment over [0, 2 s]."""
    return wg.evaluate_plan(task, ["-R-R"], [], theta0=grasp.theta)


@pytest.fixture(scope="session")
def sliding_plan(task, grasp) -> wg.PlanResult:
    """Rolling to 1 s, then finger 2 slides; finger 2's first link touches at about 1.75 s."""
    return wg.evaluate_plan(task, ["-R-R", "-R-S"], [1.0], theta0=grasp.theta)


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)
