"""A point contact between a robot frame and a flat surface.

Force variables λ_c (N): the components of the force *on the robot* along the columns of ``basis``
(WORLD unit vectors).  The last column is the surface's outward normal n for a unilateral contact, so
λ_c[-1] = f_n ≥ 0.  Three bases are usual:
  - frictionless: basis = [n] (one component);
  - planar robot with friction: basis = [t, n], t the surface tangent in the motion plane;
  - 3-D with friction: basis = [t1, t2, n].

Equality rows (rigid contact, drift-stabilised):  Bᵀ J_lin q̈ + Bᵀ J̇_lin v = −K_d Bᵀ ṗ − K_p g n̂
with g the normal gap error (m) of the frame from the surface (frame-to-plane distance minus ``offset``,
usually the tool radius), applied to the normal row only.  Inequality rows on λ_c:
  - normal bounds f_min ≤ f_n ≤ f_max (unilateral only);
  - friction pyramid with ``n_facets`` facets inscribed in the Coulomb cone ‖f_t‖ ≤ μ f_n:
    (cos θ_i t1 + sin θ_i t2)·f_t ≤ μ cos(π / n_facets) f_n, θ_i = 2π i / n_facets (3-D), or
    |f_t| ≤ μ f_n (planar, two rows).
When ``active`` is False the formulation replaces the rows by λ_c = 0 (the contact is broken) and these
bounds are relaxed.

A *sliding* contact (``sliding_mu`` > 0) models kinetic Coulomb friction on a surface the frame slides
along: one force variable f_n (the normal force), one equality row along n, and a force on the robot of
f_n (n − μ ŝ), ŝ = v_t / sqrt(‖v_t‖² + v_ε²) the smoothed direction of the tangential velocity v_t
(v_ε = ``slip_velocity``, m/s).  Its dynamics column is then −J_linᵀ (n − μ ŝ) f_n instead of −J_cᵀ f_n.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from wbc.protocol import Contact, Layout, check_gain
from wbc.state import RobotState

if TYPE_CHECKING:  # the type only: importing ``robots`` would load MuJoCo, which the engine does not need
    from robots.scene import Surface


class PointContact(Contact):
    """See the module docstring.

    Args:
        name: contact name (forces and measurements are keyed by it).
        frame: the robot frame at the contact (for a spherical tool: the sphere centre).
        basis: 3 x dim matrix of WORLD unit vectors; the last is the outward normal if unilateral.
        mu: friction coefficient (> 0) when the basis has tangent columns; ignored if frictionless.
        n_facets: facets of the friction pyramid (>= 3) for a 3-D basis.
        f_min, f_max: normal-force bounds (N), 0 <= f_min <= f_max.
        bilateral: no inequality rows (the surface can pull as well as push).
        surface: the surface (for the gap error); None disables the position term.
        offset: frame-to-surface distance at contact (m), e.g. the tool radius.
        kp, kd: drift stabilisation gains (1/s², 1/s).
    """

    constant_matrix = True  # the normal and friction rows do not depend on the state

    def __init__(self, name: str, frame: str, basis, mu: float = 0.0, n_facets: int = 4, f_min: float = 0.0,
                 f_max: float = 1e4, bilateral: bool = False, surface: Surface | None = None, offset: float = 0.0,
                 kp: float = 0.0, kd: float = 10.0, active: bool = True, sliding_mu: float = 0.0,
                 slip_velocity: float = 0.01):
        self.name = name
        self.frame = frame
        B = np.array(basis, dtype=float)
        if B.ndim == 1:
            B = B.reshape(3, 1)
        if B.shape[0] != 3 or not 1 <= B.shape[1] <= 3:
            raise ValueError(f"contact {name!r}: basis must be 3 x 1, 3 x 2 or 3 x 3, got {B.shape}")
        if not np.all(np.isfinite(B)) or not np.allclose(B.T @ B, np.eye(B.shape[1]), atol=1e-9):
            raise ValueError(f"contact {name!r}: basis columns must be finite orthonormal WORLD directions")
        self.basis = B
        self.dim = B.shape[1]
        self.bilateral = bool(bilateral)
        self.has_friction = self.dim > 1 and not self.bilateral
        if self.has_friction and not (np.isfinite(mu) and mu > 0):
            raise ValueError(f"contact {name!r}: friction coefficient mu must be > 0 with tangent directions, got {mu}")
        self.mu = float(mu)
        if self.dim == 3 and self.has_friction and int(n_facets) < 3:
            raise ValueError(f"contact {name!r}: a friction pyramid needs n_facets >= 3, got {n_facets}")
        self.n_facets = int(n_facets)
        if not (np.isfinite(f_min) and np.isfinite(f_max) and 0 <= f_min <= f_max):
            raise ValueError(f"contact {name!r}: normal-force bounds need 0 <= f_min <= f_max, got {f_min}, {f_max}")
        self.f_min, self.f_max = float(f_min), float(f_max)
        self.surface = surface
        self.offset = float(offset)
        self.kp = float(check_gain(f"contact {name!r}", "kp", kp)[0])
        self.kd = float(check_gain(f"contact {name!r}", "kd", kd)[0])
        self.active = bool(active)
        if not (np.isfinite(sliding_mu) and sliding_mu >= 0):
            raise ValueError(f"contact {name!r}: sliding friction coefficient must be finite and >= 0, got {sliding_mu}")
        if sliding_mu > 0 and B.shape[1] != 1:
            raise ValueError(f"contact {name!r}: a sliding contact has the normal as its only basis column")
        if not (np.isfinite(slip_velocity) and slip_velocity > 0):
            raise ValueError(f"contact {name!r}: slip_velocity must be > 0 (m/s), got {slip_velocity}")
        self.sliding_mu = float(sliding_mu)
        self.slip_velocity = float(slip_velocity)
        self.n_in = 0 if self.bilateral else 1 + self._n_friction_rows()
        self._friction = self._friction_rows()
        self._BT = np.ascontiguousarray(B.T)

    @classmethod
    def on_surface(cls, name: str, frame: str, surface: Surface, plane: tuple[int, int] | None = None,
                   mu: float | None = None, offset: float = 0.0, sliding: bool = False,
                   **kwargs) -> "PointContact":
        """A unilateral contact against ``surface``: frictionless if its mu is 0, planar if ``plane`` gives
        the WORLD axes (e.g. (0, 2) for x-z) of a planar robot, otherwise 3-D; with ``sliding`` a sliding
        contact with kinetic friction mu (see the module docstring)."""
        mu = surface.mu if mu is None else mu
        basis = cls.surface_basis(surface.rotation, mu, plane, sliding)
        if sliding:
            return cls(name, frame, basis, surface=surface, offset=offset, sliding_mu=mu, **kwargs)
        return cls(name, frame, basis, mu=mu, surface=surface, offset=offset, **kwargs)

    @staticmethod
    def surface_basis(rotation: np.ndarray, mu: float, plane: tuple[int, int] | None = None,
                      sliding: bool = False) -> np.ndarray:
        """The force basis ``on_surface`` gives a contact on a surface whose rotation (WORLD) has the columns
        (t1, t2, n): [n] for a sliding or frictionless contact, [t, n] for a planar robot (t = the tangent in its
        motion plane, ``plane`` its WORLD axes), else (t1, t2, n)."""
        R = np.asarray(rotation, dtype=float)
        n = R[:, 2]
        if sliding or mu == 0:
            return n.reshape(3, 1).copy()
        if plane is not None:
            out = np.zeros(3)
            out[3 - sum(plane)] = 1.0
            t = np.cross(out, n)
            return np.column_stack([t / np.linalg.norm(t), n])
        return R.copy()

    @property
    def normal(self) -> np.ndarray:
        return self.basis[:, -1]

    def _n_friction_rows(self) -> int:
        if not self.has_friction:
            return 0
        return 2 if self.dim == 2 else self.n_facets

    def _friction_rows(self) -> np.ndarray:
        rows = np.zeros((self._n_friction_rows(), self.dim))
        if not self.has_friction:
            return rows
        if self.dim == 2:
            rows[0] = [1.0, -self.mu]
            rows[1] = [-1.0, -self.mu]
        else:
            c = self.mu * np.cos(np.pi / self.n_facets)
            for i in range(self.n_facets):
                th = 2 * np.pi * i / self.n_facets
                rows[i] = [np.cos(th), np.sin(th), -c]
        return rows

    def bind(self, layout: Layout, state: RobotState) -> None:
        self._index = state.register_frame(self.frame)

    def force_jacobian(self, state: RobotState, Jc: np.ndarray) -> np.ndarray:
        """The map from λ_c to joint torques, transposed (dim x nv): J_c, or for a sliding contact
        (n − μ ŝ)ᵀ J_lin."""
        if self.sliding_mu == 0.0:
            return Jc
        k = self._index
        n = self.basis[:, 0]
        v = state.velocity[k][:3]
        v_t = v - n * (n @ v)
        s_hat = v_t / np.sqrt(v_t @ v_t + self.slip_velocity ** 2)
        return ((n - self.sliding_mu * s_hat) @ state.J[k][:3]).reshape(1, -1)

    def gap(self, state: RobotState) -> float:
        """Normal distance error (m): frame-to-surface distance minus ``offset`` (0 without a surface)."""
        if self.surface is None:
            return 0.0
        return self.surface.signed_distance(state.placement[self._index].translation) - self.offset

    def motion_rows(self, state: RobotState, Jc: np.ndarray, rhs: np.ndarray) -> None:
        """Bᵀ J_lin (dim x nv) and −Bᵀ J̇_lin v − K_d Bᵀ ṗ − K_p g n̂ (see the module docstring)."""
        k = self._index
        BT = self._BT
        np.matmul(BT, state.J[k][:3], out=Jc)
        np.matmul(BT, state.drift[k][:3], out=rhs)
        np.negative(rhs, out=rhs)
        if self.kd:
            rhs -= self.kd * (BT @ state.velocity[k][:3])
        if self.kp:
            rhs[-1] -= self.kp * self.gap(state)

    def force_bounds(self, C: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        """Normal-force bounds, then the friction rows (relaxed to ±inf while the contact is broken)."""
        if self.bilateral:
            return
        C[0, -1] = 1.0
        lower[0], upper[0] = (self.f_min, self.f_max) if self.active else (-np.inf, np.inf)
        nf = self._friction.shape[0]
        if nf:
            C[1:] = self._friction
            lower[1:] = -np.inf
            upper[1:] = 0.0 if self.active else np.inf
