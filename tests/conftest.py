"""Shared fixtures: robots are built once per session (the Panda takes a moment to load)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

import robots


@functools.lru_cache(maxsize=None)
def cached_robot(name: str, scene: str = "none"):
    surfaces = {"none": (), "wall": (robots.wall(x=1.8),), "table": (robots.table(height=0.3),)}[scene]
    return robots.load(name, surfaces=surfaces)


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


def random_state(robot, rng, speed: float = 1.0):
    """A random configuration within the joint limits (±π for the planar arms) and a random velocity."""
    lo = np.maximum(robot.model.lowerPositionLimit, -np.pi)
    hi = np.minimum(robot.model.upperPositionLimit, np.pi)
    q = rng.uniform(lo, hi)
    v = rng.uniform(-speed, speed, robot.nv)
    return q, v
