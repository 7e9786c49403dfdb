"""Find a scenario defined by one of the scripts in this folder (for compare.py, robustness.py, ...).

The scripts are plain files, not a package: they are imported by path.  Run from this folder's scripts,
``from scenario_lookup import load_module, load_scenario`` works because Python puts the script's folder
first on ``sys.path``.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

HERE = Path(__file__).resolve().parent


def load_module(script: str):
    """Import scenarios/<script>.py as a module."""
    spec = importlib.util.spec_from_file_location(f"scenario_{script}", HERE / f"{script}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_scenario(name: str):
    """Scenario ``name``: ``SCENARIO`` of scenarios/<name>.py, or an entry of a script's ``SCENARIOS``
    (``wipe_demanding`` is defined in wipe.py)."""
    script = name if (HERE / f"{name}.py").exists() else name.split("_")[0]
    module = load_module(script)
    return getattr(module, "SCENARIOS", {}).get(name) or module.SCENARIO
