"""The conditioning check's pieces (wbc/conditioning.py): each task's ``motion_jacobian`` is the q̈ block its
``fill`` writes and touches nothing of the run; the design rank of a set of primary rows is the rank the rows have
at random configurations (an SVD there is the oracle) and no less at a singular one; a task without
``motion_jacobian`` leaves it unknown and the ratio falls back to the threshold on the singular values."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from tasks import (AccelerationRegularization, BaseOrientationTask, CentroidalMomentumTask, CoMTask, ContactForceTask,
                   ForceRegularization, FrameOrientationTask, FramePositionTask, FrameTask, PointContact, PostureTask,
                   SurfaceContact, SwingFootTask, TorqueRegularization)
from tests.conftest import cached_robot
from tests.legged_helpers import legged_robot, random_floating_state
from tests.test_native import panda_pose
from wbc import QPController
from wbc.conditioning import STRUCTURAL_RANK, DesignRanks, primary_pieces, primary_rows
from wbc.formulation import QPFormulation
from wbc.protocol import Layout, Task, TickContext
from wbc.state import RobotState


def arm_tasks(robot):
    M = panda_pose(robot)
    tilted = pin.exp3(np.array([0.2, -0.3, 0.4]))
    names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
    return [FrameTask(robot.tool_frame, position=M.translation, orientation=M.rotation),
            FrameTask(robot.tool_frame, position=M.translation, orientation=M.rotation, mask=(1, 0, 1, 0, 1, 1),
                      axes=tilted, name="tilted"),
            FramePositionTask(robot.tool_frame, M.translation, mask=(1, 1, 0), axes=tilted),
            FrameOrientationTask(robot.tool_frame, M.rotation, mask=(0, 1, 1)),
            PostureTask(robot.q0, weight=1e-2),
            PostureTask(robot.q0, joints=[names[1], names[4]], name="subset"),
            AccelerationRegularization(1e-4), TorqueRegularization(1e-5), ForceRegularization(1e-5)]


def legged_tasks(robot):
    foot = robot.feet[0].frame
    return [CoMTask(np.zeros(3), mask=(1, 0, 1)), BaseOrientationTask(np.eye(3), mask=(1, 1, 0)),
            CentroidalMomentumTask(lambda t: (np.zeros(6), np.zeros(6)), mask=(0, 0, 1, 1, 1, 1)),
            SwingFootTask(foot, 0.0, 0.3, np.zeros(3), name="swing")]


@pytest.mark.parametrize("name", ["panda", "solo12"])
def test_motion_jacobian_is_the_qdd_block_fill_writes(name, rng):
    robot = cached_robot("panda", "table") if name == "panda" else legged_robot("solo12")
    frame = robot.feet[0].frame if name == "solo12" else robot.tool_frame
    contact = PointContact("c", frame, np.eye(3), mu=0.5)
    tasks = arm_tasks(robot) if name == "panda" else legged_tasks(robot) + [PostureTask(robot.q0, weight=1e-2)]
    tasks.append(ContactForceTask(contact, [0.0, 0.0, 10.0]))
    f = QPFormulation(robot.model, tasks, [contact])
    for _ in range(3):
        f.update_state(*random_floating_state(robot, rng, spread=0.5))
        f.assemble(TickContext(0.1, {}, 1e-3))
        for t in f.tasks:
            np.testing.assert_array_equal(t.motion_jacobian(f.state), f.A_task[f.task_rows[t.name], :f.layout.nv],
                                          err_msg=t.name)


def test_motion_jacobian_captures_nothing(rng):
    """A swing task with ``start=None`` captures the foot's pose at its first tick after lift-off: evaluating its
    rows on a twin state at another configuration first leaves that capture to the real tick."""
    solo = legged_robot("solo12")
    task = SwingFootTask(solo.feet[0].frame, 0.0, 0.3, np.zeros(3))
    f = QPFormulation(solo.model, [task])
    twin = f.state.twin()
    twin.update(*random_floating_state(solo, rng, spread=0.5))
    J = task.motion_jacobian(twin)
    f.update_state(solo.q0, np.zeros(solo.nv))
    f.assemble(TickContext(0.1, {}, 1e-3))
    assert not np.array_equal(J, f.A_task[:, :solo.nv])
    np.testing.assert_allclose(task.start, f.state.placement[0].translation, atol=1e-15)


def design_case(name: str):
    """(robot, tasks, contacts, the design rank of all their rows)."""
    if name == "planar_frame":  # six rows on a planar arm: y, θ_x, θ_z are zero at every configuration
        robot = cached_robot("planar_3r")
        return robot, [FrameTask(robot.tool_frame, position=np.zeros(3), orientation=np.eye(3))], [], 3
    if name == "point_twice":  # a contact and a position task on one point: the same three rows twice
        robot = cached_robot("panda", "table")
        contact = PointContact("c", robot.tool_frame, np.eye(3), mu=0.5)
        return robot, [FramePositionTask(robot.tool_frame, np.zeros(3))], [contact], 3
    if name == "pose_and_point":
        robot = cached_robot("panda", "table")
        M = panda_pose(robot)
        return robot, [FrameTask(robot.tool_frame, position=M.translation, orientation=M.rotation)], \
            [PointContact("c", robot.tool_frame, np.eye(3), mu=0.5)], 6
    if name == "four_feet":
        robot = legged_robot("solo12")
        return robot, [], [PointContact(f.frame, f.frame, np.eye(3), mu=0.5) for f in robot.feet], 12
    robot = legged_robot("talos")  # two soles (12 rows each, 3N − 6 = 6 of them 0 = 0 by design) and the CoM
    return robot, [CoMTask(np.zeros(3))], [SurfaceContact.rectangle(f.name, f.frame, f.half_extent, axes=np.eye(3))
                                             for f in robot.feet], 15


@pytest.mark.parametrize("name", ["planar_frame", "point_twice", "pose_and_point", "four_feet", "two_soles"])
def test_design_rank_is_the_rank_at_random_configurations(name, rng):
    robot, tasks, contacts, expected = design_case(name)
    f = QPFormulation(robot.model, tasks, contacts)
    ranks = DesignRanks(f)
    for _ in range(3):
        q = pin.integrate(robot.model, robot.q0, rng.uniform(-1.0, 1.0, robot.nv))
        f.update_state(q, np.zeros(robot.nv))
        f.assemble(TickContext(0.0, {}, 1e-3))
        pieces = primary_pieces(f, 1e-2)
        assert len(pieces) == len(tasks) + len(contacts)
        sv = np.linalg.svd(primary_rows(f, pieces)[0], compute_uv=False)
        assert np.count_nonzero(sv > STRUCTURAL_RANK * sv[0]) == ranks.rank(pieces) == expected


def test_design_rank_holds_at_an_exact_singularity():
    """The planar arm stretched out (q = 0): its task rows have rank 2 there, the design rank stays 3, so
    ρ = σ_3/σ_1 = 0 (where the threshold on this configuration's singular values alone gave σ_2/σ_1 = 0.15)."""
    robot = cached_robot("planar_3r")
    qp = QPController(robot, [FrameTask(robot.tool_frame, position=np.zeros(3), orientation=np.eye(3)),
                              AccelerationRegularization(1e-6), TorqueRegularization(1e-6)], path="python")
    qp.compute(np.zeros(3), np.zeros(3), 0.0)
    cond = qp.conditioning()
    sv = np.linalg.svd(primary_rows(qp.formulation, primary_pieces(qp.formulation, 1e-2))[0], compute_uv=False)
    assert np.count_nonzero(sv > STRUCTURAL_RANK * sv[0]) == 2 and sv[1] / sv[0] > 0.1
    assert cond.design_rank == 3 and cond.ratio < 1e-12 and cond.rows == ("task 'frame_task[tool]'",)


class JointRowsTask(Task):
    """q̈_i = 0 on the given dofs, written in Python without ``motion_jacobian``."""

    def __init__(self, dofs, weight: float = 1.0, name: str = "joint_rows"):
        self.dofs, self.weight, self.name, self.dim = list(dofs), weight, name, len(dofs)

    def bind(self, layout: Layout, state: RobotState) -> None:
        pass

    def fill(self, state: RobotState, tick: TickContext, A: np.ndarray, b: np.ndarray) -> None:
        A[np.arange(self.dim), self.dofs] = 1.0
        b[:] = 0.0


def test_unknown_design_rank_falls_back_to_the_threshold(rng):
    """A primary task without ``motion_jacobian``: the design rank is unknown (None) and ρ is the smallest
    singular value above STRUCTURAL_RANK σ_max over σ_max, here with the same row twice (a structural zero)."""
    robot = cached_robot("planar_3r")
    qp = QPController(robot, [JointRowsTask([0, 1]), JointRowsTask([1], name="again"),
                              AccelerationRegularization(1e-6), TorqueRegularization(1e-6)], path="python")
    qp.compute(*random_floating_state(robot, rng, spread=0.5), 0.0)
    cond = qp.conditioning()
    assert cond.design_rank is None
    assert cond.ratio == pytest.approx(1.0 / np.sqrt(2.0), rel=1e-12)  # σ = √2, 1 and a structural 0
