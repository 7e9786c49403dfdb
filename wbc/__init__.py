"""wbc: whole-body control by quadratic programming, and the classic hybrid motion/force laws.

Main pieces:
  - ``wbc.QPController``: one QP per tick over [q̈; τ; λ] built from ``tasks`` objects;
  - ``wbc.HybridTask`` / ``wbc.build_qp``: the common hybrid motion/force task of the comparison;
  - ``wbc.run``: closed loop against MuJoCo, returning a ``wbc.RunLog``;
  - ``wbc.Controller``, ``wbc.ControlResult``, ``wbc.Status``: the interface every controller shares.
"""

from wbc.controller import ControlResult, Controller, Status
from wbc.hybrid import HybridTask, build_qp
from wbc.log import RunLog
from wbc.qp_controller import QPController
from wbc.simulation import MujocoSimulation, run

__all__ = ["ControlResult", "Controller", "HybridTask", "MujocoSimulation", "QPController", "RunLog", "Status",
           "build_qp", "run"]
