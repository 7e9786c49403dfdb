"""The layers import one way (docs/DESIGN.md): the engine and the task vocabulary load neither MuJoCo nor
meshcat nor any layer above them; the study layer (``wbc.hybrid``'s maths, ``wbc.legged``'s task and laws) and
the fault monitor load no simulator.  Each check imports in a fresh interpreter, so that what the test process
already loaded does not hide an import."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

ABOVE_THE_ENGINE = ("wbc.hybrid", "wbc.legged", "wbc.simulation", "wbc.view", "wbc.campaign", "scenarios",
                    "mujoco", "meshcat")


def loaded_after(statement: str) -> list[str]:
    """The top-level and wbc modules loaded by ``statement`` in a fresh interpreter."""
    code = f"import json, sys\n{statement}\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def offending(modules: list[str], forbidden) -> list[str]:
    return [m for m in modules if any(m == f or m.startswith(f + ".") for f in forbidden)]


def test_the_engine_and_the_tasks_load_nothing_above_them():
    assert offending(loaded_after("import wbc, tasks, wbc.monitor, wbc.native"), ABOVE_THE_ENGINE) == []


@pytest.mark.parametrize("statement", ["import wbc.hybrid.laws, wbc.hybrid.task, wbc.hybrid.qp",
                                       "import wbc.legged.task, wbc.legged.laws, wbc.legged.qp",
                                       "import wbc.campaign"])
def test_the_study_layers_maths_load_no_simulator_and_no_viewer(statement):
    assert offending(loaded_after(statement), ("mujoco", "meshcat", "wbc.simulation", "wbc.view", "scenarios")) == []
