"""wbc: whole-body control by quadratic programming, and the classic hybrid motion/force laws.

The engine (this package's top level; it loads neither MuJoCo nor meshcat):
  - ``wbc.QPController``: one QP per tick over [q̈; τ; λ] built from ``tasks`` objects;
  - ``wbc.Controller``, ``wbc.ControlResult``, ``wbc.Status``: the interface every controller shares;
  - ``wbc.RobotState`` (one pinocchio pass per tick), ``wbc.protocol`` (what tasks implement),
    ``wbc.formulation``, ``wbc.solvers``, ``wbc.relaxation``, ``wbc.reference``, ``wbc.ik``, ``wbc.switching``,
    ``wbc.monitor`` (a fault monitor around any controller) and ``wbc.native`` (the compiled tick's binding).
On top of it, each its own layer: ``wbc.simulation`` (closed loop against MuJoCo, logs, metrics, injected
faults), ``wbc.hybrid`` (the hybrid motion/force study: task description, closed-form laws, uncertainty,
scenarios), ``wbc.legged`` (the floating-base scenarios' data and the projector laws on a floating base),
``wbc.campaign`` (many runs as statistics, on every core or on Ray) and ``wbc.view`` (meshcat).
docs/DESIGN.md draws the map.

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

from wbc.controller import (ControlResult, Controller, ControllerWrapper,  # noqa: E402 (after the build choice)
                            Status)
from wbc.qp_controller import QPController  # noqa: E402
from wbc.state import RobotState  # noqa: E402

__all__ = ["ControlResult", "Controller", "ControllerWrapper", "QPController", "RobotState", "Status"]
