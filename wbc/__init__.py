"""wbc: whole-body control by quadratic programming, and the classic hybrid motion/force laws.

Main pieces:
  - ``wbc.QPController``: one QP per tick over [q̈; τ; λ] built from ``tasks`` objects;
  - ``wbc.HybridTask`` / ``wbc.build_qp``: the common hybrid motion/force task of the comparison;
  - ``wbc.run``: closed loop against MuJoCo, returning a ``wbc.RunLog``;
  - ``wbc.Controller``, ``wbc.ControlResult``, ``wbc.Status``: the interface every controller shares.

Reproducible runs: importing wbc makes proxsuite load its generic (non-SIMD) build, unless proxsuite was
imported first or ``WBC_DETERMINISTIC=0`` is set.  Its AVX2 and AVX-512 builds round differently with the
heap addresses of their work arrays (two identical runs then differ by about 1e-13 N m); the generic build
is bit-reproducible and, on the small QPs here, no slower (24.6 against 27.1 µs per solve, measured on
this project's 2-core machine).
"""

import os as _os
import sys as _sys
import types as _types

if _os.environ.get("WBC_DETERMINISTIC", "1") != "0" and "proxsuite" not in _sys.modules:
    _shim = _types.ModuleType("proxsuite.instructionset")  # proxsuite asks it which build to load
    _shim.has_AVX512F = _shim.has_AVX2 = lambda: False
    _sys.modules["proxsuite.instructionset"] = _shim

from wbc.controller import ControlResult, Controller, Status
from wbc.hybrid import HybridTask, build_qp
from wbc.log import RunLog
from wbc.qp_controller import QPController
from wbc.simulation import MujocoSimulation, run

__all__ = ["ControlResult", "Controller", "HybridTask", "MujocoSimulation", "QPController", "RunLog", "Status",
           "build_qp", "run"]
