"""Import a script of ``scenarios/`` as a module (the scripts are not a package), with the scenarios'
own loader."""

from __future__ import annotations

import sys
from pathlib import Path

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
if str(SCENARIOS) not in sys.path:
    sys.path.append(str(SCENARIOS))

from scenario_lookup import load_module as load_scenario  # noqa: E402

__all__ = ["load_scenario"]
