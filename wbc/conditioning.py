"""How close the QP's primary rows are to losing rank: the rows, their rank by design, and the ratio ρ.

The *primary rows* B (rows x nv) are the q̈ columns of the active contacts' rows J_c and of the tasks whose
weight is at least ``weight_ratio`` of the largest task weight and whose q̈ block is not zero at this tick
(``primary_pieces``).  Near a kinematic singularity they lose rank together (docs/REFERENCES.md [28]).

Some of their singular values are zero at every configuration, by the task set's own design: a contact and a
position task on one point (the same three rows twice), a six-row frame task on a planar arm (three rows
always zero), a sole's 3N − 6 rows 0 = 0.  A singularity is the loss of a direction beyond those, so the check
needs the rows' *design rank* r, the rank B has at a generic configuration.  ``DesignRanks`` measures it once
per set of primary pieces, at ``DesignRanks.DRAWS`` configurations drawn at random around the neutral one
(``pin.integrate`` of a draw uniform in [−1, 1] per velocity coordinate, a fixed seed), as the largest count of
singular values above ``STRUCTURAL_RANK`` σ_max: the configurations where B has a lower rank are a set of
measure zero, which a random draw misses.  The pieces' rows come from their ``motion_jacobian`` (tasks) and
``motion_rows`` (contacts), functions of the state alone, evaluated on a twin of the robot state
(``RobotState.twin``) so that nothing of the run is touched.

Then, singular values in decreasing order,

    ρ = σ_r / σ_1        (dimensionless; 1 when there are no primary rows or σ_1 = 0)

which is 0 at an exact singularity, where σ_r = 0: no threshold on the singular values of one configuration can
tell that zero from a structural one.  A task written without ``motion_jacobian`` leaves its sets' design rank
unknown; ρ then falls back to the smallest singular value above ``STRUCTURAL_RANK`` σ_1, which sees a
singularity as it is approached but not at the exact point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.formulation import QPFormulation

#: singular values at or below this fraction of σ_max count as zero when a design rank is measured (and in
#: the fallback for a design rank unknown)
STRUCTURAL_RANK = 1e-9


@dataclass(frozen=True)
class Conditioning:
    """How close the QP's primary rows are to losing rank, at the last assembled tick (``QPController.conditioning``).

    Attributes:
        ratio: ρ = σ_r / σ_max of the stacked q̈ blocks of the primary rows, r their design rank (dimensionless;
            1 when there is none; see the module docstring): the rows that are dependent at every configuration
            (a rotation row of an arm whose joints cannot rotate its tool, the same row in a contact and a task)
            are the task set's own design, not a singularity.
        sigma_min, sigma_max: σ_r and σ_max (units of the rows: m/rad for a tool's linear rows).
        rows: the pieces ("contact 'tool'", "task 'tool_motion'") whose rows make up the nearly lost direction
            (left singular vector components above 0.1 in magnitude).
        direction: the joint-space direction (unit, nv) in which they lose rank (right singular vector).
        design_rank: r, or None when a primary task cannot say (then σ_r is the smallest singular value above
            ``STRUCTURAL_RANK`` σ_max).
    """

    ratio: float
    sigma_min: float
    sigma_max: float
    rows: tuple[str, ...]
    direction: np.ndarray
    design_rank: int | None = None


def primary_pieces(f: QPFormulation, weight_ratio: float) -> tuple[int, ...]:
    """The pieces whose rows are primary at the last assembled tick (module docstring), numbered as the compiled
    tick numbers them: contact i of ``f.contacts`` as i, task j of ``f.tasks`` as len(f.contacts) + j."""
    n_contacts = len(f.contacts)
    pieces = [i for i, c in enumerate(f.contacts) if c.active and c.dim > 0]
    w_max = max((t.weight for t in f.tasks), default=0.0)
    qdd = f.layout.qdd
    for j, t in enumerate(f.tasks):
        rows = f.task_rows[t.name]
        if t.dim > 0 and t.weight > 0 and t.weight >= weight_ratio * w_max and np.any(f.A_task[rows, qdd]):
            pieces.append(n_contacts + j)
    return tuple(pieces)


def piece_name(f: QPFormulation, piece: int) -> str:
    """"contact 'name'" or "task 'name'" for a piece numbered as in ``primary_pieces``."""
    n_contacts = len(f.contacts)
    return f"contact {f.contacts[piece].name!r}" if piece < n_contacts else f"task {f.tasks[piece - n_contacts].name!r}"


def primary_rows(f: QPFormulation, pieces: tuple[int, ...]) -> tuple[np.ndarray, list[str]]:
    """B, the q̈ columns of the pieces' rows at the last assembled tick (J_c rows, then A_task rows, in the
    order of ``pieces``), and the owner of each row (``piece_name``)."""
    n_contacts = len(f.contacts)
    blocks, owners = [], []
    for p in pieces:
        if p < n_contacts:
            c = f.contacts[p]
            o = f.layout.contact_offsets[c.name]
            blocks.append(f.Jc[o:o + c.dim])
        else:
            t = f.tasks[p - n_contacts]
            blocks.append(f.A_task[f.task_rows[t.name], f.layout.qdd])
        owners += [piece_name(f, p)] * blocks[-1].shape[0]
    return np.concatenate(blocks), owners


def ratio_index(sv: np.ndarray, design_rank: int | None) -> int:
    """The index of σ_r in the decreasing singular values ``sv`` (σ_1 = sv[0] > 0): r − 1 for a design rank
    r > 0, else (unknown, or rows zero by design that are not) the last one above ``STRUCTURAL_RANK`` σ_1."""
    if design_rank:
        return min(design_rank, sv.size) - 1
    return int(np.flatnonzero(sv > STRUCTURAL_RANK * sv[0])[-1])


class DesignRanks:
    """The design rank of each set of primary pieces of one formulation (module docstring), measured when the
    set is first asked for and kept: it depends on the model and on how the pieces' rows are made, not on the
    state or the time.  One measure costs ``DRAWS`` state updates and SVDs (about a millisecond on a humanoid)."""

    DRAWS = 2
    SEED = 0

    def __init__(self, formulation: QPFormulation):
        self._f = formulation
        self._ranks: dict[tuple[int, ...], int | None] = {}
        self._twins: list | None = None  # the twin states at the drawn configurations, made on first use

    def rank(self, pieces: tuple[int, ...]) -> int | None:
        """r of the rows of ``pieces`` (numbered as in ``primary_pieces``); None when a task among them has no
        ``motion_jacobian`` or evaluating a piece's rows failed."""
        if pieces not in self._ranks:
            self._ranks[pieces] = self._measure(pieces)
        return self._ranks[pieces]

    def _drawn_states(self) -> list:
        if self._twins is None:
            state = self._f.state
            rng = np.random.default_rng(self.SEED)
            self._twins = []
            for _ in range(self.DRAWS):
                twin = state.twin()
                q = pin.integrate(state.model, pin.neutral(state.model), rng.uniform(-1.0, 1.0, state.nv))
                twin.update(q, np.zeros(state.nv))
                self._twins.append(twin)
        return self._twins

    def _measure(self, pieces: tuple[int, ...]) -> int | None:
        f = self._f
        n_contacts, nv = len(f.contacts), f.layout.nv
        try:
            rank = 0
            for state in self._drawn_states():
                blocks = []
                for p in pieces:
                    if p < n_contacts:
                        c = f.contacts[p]
                        Jc = np.zeros((c.dim, nv))
                        c.motion_rows(state, Jc, np.zeros(c.dim))
                        blocks.append(Jc)
                    else:
                        J = f.tasks[p - n_contacts].motion_jacobian(state)
                        if J is None:
                            return None
                        blocks.append(J)
                sv = np.linalg.svd(np.concatenate(blocks), compute_uv=False)
                if sv.size and sv[0] > 0.0 and np.isfinite(sv[0]):
                    rank = max(rank, int(np.count_nonzero(sv > STRUCTURAL_RANK * sv[0])))
            return rank
        except Exception:  # a piece that cannot be evaluated elsewhere: the check falls back (module docstring)
            return None
