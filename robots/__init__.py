"""Named robots: each one pinocchio model and one MuJoCo model of the same machine.

    >>> import robots
    >>> robots.names()
    ['panda', 'planar_2r', 'planar_3r']
    >>> arm = robots.load("planar_3r", surfaces=(robots.wall(x=1.8),))
"""

from __future__ import annotations

from typing import Callable

from robots.panda import panda
from robots.planar import planar_2r, planar_3r
from robots.robot import Robot
from robots.scene import Surface, incline, table, wall

_LOADERS: dict[str, Callable[..., Robot]] = {"panda": panda, "planar_2r": planar_2r, "planar_3r": planar_3r}


def names() -> list[str]:
    """The names that :func:`load` takes."""
    return sorted(_LOADERS)


def load(name: str, **params) -> Robot:
    """Build robot ``name``; ``params`` go to its loader (e.g. ``surfaces``, ``q0``, link ``masses``)."""
    try:
        loader = _LOADERS[name]
    except KeyError:
        raise KeyError(f"unknown robot {name!r}; known robots: {names()}") from None
    return loader(**params)


__all__ = ["Robot", "Surface", "incline", "load", "names", "table", "wall"]
