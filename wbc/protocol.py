"""The small protocol that tasks, contacts and limits implement (the classes in ``tasks/``).

The decision vector of the QP is x = [q̈ (nv); τ (na); λ (nλ)], and ``Layout`` says where each block
and each contact's forces sit in it.  Every piece is *bound* once when the controller is built (it
resolves frame names, checks its sizes and parameters, and raises ``ValueError`` naming any problem),
then *filled* each tick into rows preallocated by the formulation.

- ``Task``: a cost  weight · ‖A x − b‖²  of ``dim`` rows.
- ``Contact``: ``dim`` force components λ_c (in a basis of WORLD directions, force on the robot), ``dim``
  equality rows  J_c q̈ + J̇_c v = a*  (rigid contact with drift stabilisation, ``motion_rows``), and
  ``n_in`` inequality rows on λ_c (friction pyramid, normal-force bounds, ``force_bounds``).  Its −J_fᵀ
  (``force_jacobian``, J_c unless the contact says otherwise) enters the dynamics rows.  The closed-form
  laws of ``wbc.hybrid`` read the same ``motion_rows``.
- ``Constraint``: ``n_in`` inequality rows  l ≤ C x ≤ u  (torque bounds, joint limits).

Every tick is described to the pieces by a ``TickContext``: the time, the measured contact forces and the
control period.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from wbc.state import RobotState


@dataclass
class Layout:
    """Sizes and offsets of x = [q̈; τ; λ]."""

    nv: int
    na: int
    contact_offsets: dict[str, int] = field(default_factory=dict)
    contact_dims: dict[str, int] = field(default_factory=dict)

    @property
    def n_forces(self) -> int:
        return sum(self.contact_dims.values())

    @property
    def nx(self) -> int:
        return self.nv + self.na + self.n_forces

    @property
    def qdd(self) -> slice:
        return slice(0, self.nv)

    @property
    def tau(self) -> slice:
        return slice(self.nv, self.nv + self.na)

    @property
    def forces(self) -> slice:
        return slice(self.nv + self.na, self.nx)

    def force_slice(self, contact: str) -> slice:
        """Where contact ``contact``'s force components sit in x."""
        if contact not in self.contact_offsets:
            raise ValueError(f"unknown contact {contact!r}; contacts: {list(self.contact_offsets)}")
        start = self.nv + self.na + self.contact_offsets[contact]
        return slice(start, start + self.contact_dims[contact])


@dataclass
class TickContext:
    """What a tick knows besides the robot state: time ``t`` (s), the measured contact forces and the
    control period ``dt`` (s).

    ``measured`` maps a contact name to the force on the robot (3-vector, WORLD, N)."""

    t: float
    measured: Mapping[str, np.ndarray]
    dt: float


class Task(ABC):
    """A weighted least-squares cost on x."""

    name: str
    weight: float
    dim: int

    @abstractmethod
    def bind(self, layout: Layout, state: RobotState) -> None:
        """Resolve names and check sizes; raise ValueError naming the problem."""

    @abstractmethod
    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        """Write this task's rows: A (dim x nx, zeroed by the caller) and b (dim)."""

    def motion_jacobian(self, state: RobotState) -> np.ndarray | None:
        """The q̈ columns of this task's rows A at ``state`` (dim x nv; read before the state's next update, so a
        view of its arrays will do), computed from ``state`` alone and changing nothing (``fill`` writes the same
        block): the conditioning check evaluates it at configurations the robot is not in, to learn the rank the
        primary rows have by design (``wbc.conditioning``).  None (the default) when the task does not say; the
        check then tells the structural zeros of its rows' singular values from lost directions by size alone."""
        return None

    def reset(self) -> None:
        """Forget internal state (integrators, and whatever the task captured of the run)."""

    def forget_integrators(self) -> None:
        """Forget what the task integrated, keeping what it captured of the run (e.g. a swing's start): called
        when a controller recovers from a degraded episode (``Controller.recover``).  Default: nothing."""


class Contact(ABC):
    """A contact: force variables, acceleration equality rows and inequality rows on its forces."""

    name: str
    frame: str
    dim: int
    n_in: int
    active: bool
    #: True when ``force_bounds`` writes the same matrix C every tick (only the bounds change)
    constant_matrix: bool = False

    @abstractmethod
    def bind(self, layout: Layout, state: RobotState) -> None:
        """Resolve names (register frames with ``state``); raise ValueError naming the problem."""

    @abstractmethod
    def motion_rows(self, state: RobotState, Jc: np.ndarray, rhs: np.ndarray) -> None:
        """Write J_c (dim x nv) and the right-hand side a* − J̇_c v (dim) of the rows J_c q̈ = rhs, from ``state``
        alone and changing nothing else (the conditioning check also evaluates J_c at other configurations:
        ``wbc.conditioning``)."""

    @abstractmethod
    def force_bounds(self, C: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        """Write the inequality rows lower ≤ C λ_c ≤ upper (C: n_in x dim, zeroed by the caller)."""

    def force_jacobian(self, state: RobotState, Jc: np.ndarray) -> np.ndarray:
        """J_f (dim x nv) with J_fᵀ λ_c the joint torques of the contact force: J_c unless overridden."""
        return Jc


class Constraint(ABC):
    """Inequality rows l ≤ C x ≤ u."""

    name: str
    n_in: int
    #: True when ``fill`` writes the same matrix C every tick (only the bounds change)
    constant_matrix: bool = False
    #: what kind of limit the rows are, for the fallback that relaxes infeasible rows (``wbc.relaxation``):
    #: "torque_limits" (then ``limits``, na values in N m, bound |τ|: a relaxed solution is clipped to them),
    #: "joint_limits" or "other"
    group: str = "other"

    @abstractmethod
    def bind(self, layout: Layout, state: RobotState) -> None:
        """Check sizes against the layout; raise ValueError naming the problem."""

    @abstractmethod
    def fill(self, state: RobotState, tick: TickContext, C: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        """Write the rows (C: n_in x nx, zeroed by the caller)."""


def check_weight(name: str, weight: float) -> float:
    """``weight`` as a float; raises ValueError naming ``name`` unless it is finite and >= 0."""
    w = float(weight)
    if not np.isfinite(w) or w < 0:
        raise ValueError(f"{name}: weight must be finite and >= 0, got {weight}")
    return w


def check_gain(name: str, label: str, gain) -> np.ndarray:
    """``gain`` as a 1-D float array; raises ValueError naming ``name`` and ``label`` unless all finite, >= 0."""
    g = np.atleast_1d(np.asarray(gain, dtype=float))
    if not np.all(np.isfinite(g)) or np.any(g < 0):
        raise ValueError(f"{name}: gain {label} must be finite and >= 0, got {gain}")
    return g


def check_vector(name: str, label: str, value, size: int) -> np.ndarray:
    """``value`` as a float vector of ``size`` entries (a scalar is repeated); raises ValueError naming ``name``
    and ``label`` on a wrong size or a NaN (±inf is allowed: an absent bound)."""
    arr = np.full(size, float(value)) if np.ndim(value) == 0 else np.asarray(value, dtype=float)
    if arr.shape != (size,):
        raise ValueError(f"{name}: {label} must have {size} entries, got shape {arr.shape}")
    if np.any(np.isnan(arr)):
        raise ValueError(f"{name}: {label} holds NaN")
    return arr
