"""Closed loop against MuJoCo: ``run`` (``MujocoSimulation``), its per-tick ``RunLog``, the metrics
computed from MuJoCo's own data (``wbc.simulation.metrics``) and the faults a run can be given
(``wbc.simulation.faults``: a schedule of real changes to the simulated world, applied between ticks)."""

from wbc.simulation.log import RunLog
from wbc.simulation.mujoco_loop import MujocoSimulation, run

__all__ = ["MujocoSimulation", "RunLog", "run"]
