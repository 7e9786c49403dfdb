"""The README's Python examples run as printed and do what their comments say: the wall example presses
10 N on the wall (MuJoCo's measured contact force) while its tool follows the sine reference along z (to
0.2 mm after a second); the custom task brings the Panda's tool to the height it asks for, on the Python
path, its one row's design rank known to the singularity check."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def run_block(index: int) -> dict:
    """Execute the README's ``index``-th ```python block in a namespace of its own; return the namespace."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    namespace: dict = {"__name__": f"readme_block_{index}"}
    exec(compile(blocks[index], f"README.md, python block {index}", "exec"), namespace)
    return namespace


def test_compose_a_controller_example(capsys):
    ns = run_block(0)
    log = ns["log"]
    assert set(log.status) == {"ok"}
    np.testing.assert_allclose(log.measured["tool"][-200:, 0], -10.0, atol=0.05)  # the wall pushes back 10 N (−x)
    z_ref = ns["start"][2] + 0.1 * np.sin(2 * np.pi * 0.5 * log.t)  # sine_motion(start, z, 0.1 m, 0.5 Hz)
    late = log.t >= 1.0  # past the start's transient (the reference starts moving, the arm at rest)
    assert np.max(np.abs(log.tool[late, 2] - z_ref[late])) < 2e-4
    assert capsys.readouterr().out.strip()


def test_write_your_own_task_example(capsys):
    ns = run_block(1)
    controller, log = ns["controller"], ns["log"]
    assert controller.path == "python" and set(log.status) == {"ok"}
    assert log.tool[0, 2] == pytest.approx(0.393, abs=1e-3) and log.tool[-1, 2] == pytest.approx(0.45, abs=1e-3)
    assert controller.conditioning().design_rank == 1
    assert capsys.readouterr().out.startswith("python ")
