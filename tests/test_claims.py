"""The claims table (``scenarios/claims.py``) and the judges its studies rest on.

* ``claims.py --tiny --claims 4,7`` (its ``main(argv)`` in this process, one worker: a few seconds) gives one row
  per requested claim, in order, with the keys the module documents (claim, section, settled_by, verdict,
  evidence, numbers), writes them as strict JSON and prints the markdown table.
* Physics oracles on synthetic logs (no simulation): ``sampling.stability`` calls a force loop that rings at
  20 Hz with 10 N amplitude unstable by oscillation ('o') with a ripple of 10/√2 N, a steady force error (a law
  without force term) stable, a growing motion error a divergence ('d'), a lost contact 'c', a fallback 'f';
  ``unknown_surface.true_frame_metrics`` measures the motion error along the real surface only and the force
  along the real normal; ``unknown_surface.convergence`` reads when the estimated normal stays within 1°.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from scenarios import claims, sampling, unknown_surface
from wbc.hybrid import TOOL_CONTACT
from wbc.simulation.log import RunLog

KEYS = {"claim", "section", "settled_by", "verdict", "evidence", "numbers"}
SETTLE = 0.5  # s, the contact scenarios' settle (sampling and unknown_surface read it from the scenario)
DT = 1e-3


def strict_json(text: str):
    def refuse(token):
        raise ValueError(f"non-standard JSON constant {token}")
    return json.loads(text, parse_constant=refuse)


# -- the table ---------------------------------------------------------------------------------------------------
def test_tiny_claims_give_one_row_per_claim_with_the_documented_keys(tmp_path, capsys):
    """Claim 4 (a study plan of its own: sampling's maps) and claim 7 (in the scripts' plan) in one pool."""
    path = tmp_path / "new" / "claims.json"
    rows = claims.main(["--tiny", "--claims", "7,4", "--workers", "1", "--json", str(path)])
    printed = capsys.readouterr().out
    assert len(rows) == 2
    for row in rows:
        assert set(row) == KEYS
        assert all(isinstance(row[k], str) and row[k] for k in KEYS - {"numbers"}), row
        assert isinstance(row["numbers"], dict) and row["numbers"]
        assert "§" in row["section"] and "scenarios/" in row["settled_by"]
        assert any(word in row["verdict"] for word in ("holds", "fails", "undetermined")), row["verdict"]
    four, seven = rows  # in claim order, whatever the order asked
    assert "Yabuta" in four["section"] and "sampling.py" in four["settled_by"]
    assert set(four["numbers"]["boundary"]["0.5:20"]) == set(claims.TINY.sampling_controllers)
    assert "make_break.py" in seven["settled_by"]
    assert set(seven["numbers"]["make_break"]) == set(claims.TINY.make_break_controllers)
    assert strict_json(path.read_text()) == rows  # strict: the undefined numbers are null, in the rows too
    assert "| 4 |" in printed and "| 7 |" in printed and "--tiny" in printed


# -- sampling.py's stability criterion ----------------------------------------------------------------------------
def contact_log(f_n: np.ndarray, f_ref: np.ndarray, normal, motion_error: np.ndarray | None = None,
                position: np.ndarray | None = None, status: str = "ok") -> RunLog:
    """A planar-3R-sized log at 1 kHz: the tool's contact force ``f_n`` along ``normal``, the reference
    ``f_ref``, a straight motion reference along the surface and the tool off it by ``motion_error`` (N x 3)."""
    n = f_n.size
    log = RunLog.allocate("synthetic", n, 3, 3, 3)
    log.t = DT * np.arange(n)
    log.status[:] = status
    normal = np.asarray(normal, float)
    log.measured[TOOL_CONTACT] = np.outer(f_n, normal)
    log.references["force"] = f_ref[:, None]
    ref = np.outer(0.05 * log.t, [0.0, 1.0, 0.0]) if position is None else position
    log.references["position"] = ref
    log.tool = ref + (0.0 if motion_error is None else motion_error)
    return log


@pytest.fixture(scope="module")
def wall():
    import scenarios

    scenario = scenarios.load("wall")
    assert scenario.settle == SETTLE
    return scenario, np.asarray(scenario.surface(0.0).normal)


def _t(seconds: float = 2.0) -> np.ndarray:
    return DT * np.arange(int(round(seconds / DT)))


def test_a_ringing_force_loop_is_unstable_by_oscillation(wall):
    """f_n = f_ref + 10 N sin(2π 20 Hz t): ripple 10/√2 N > 20 % of the 15 N reference, bounded, no growth."""
    scenario, normal = wall
    t = _t()
    f_ref = np.full(t.size, 15.0)
    verdict = sampling.stability(contact_log(f_ref + 10.0 * np.sin(2 * np.pi * 20.0 * t), f_ref, normal),
                                 scenario, normal)
    assert verdict["stable"] is False and verdict["why"] == ["oscillation"]
    assert verdict["force_ripple_N"] == pytest.approx(10.0 / math.sqrt(2.0), rel=0.05)
    assert verdict["peak_force_error_N"] == pytest.approx(10.0, rel=0.01)  # sampled at 1 kHz
    assert verdict["contact_loss"] == 0.0 and verdict["failed_ticks"] == 0
    assert sampling.cell_text(verdict) == "U:o"


def test_a_steady_force_error_is_stable(wall):
    """A law without force term misses the reference by a constant 4 N (more than the 3 N ripple bound): stable,
    no ripple; the RMS says how large the error is."""
    scenario, normal = wall
    t = _t()
    f_ref = np.full(t.size, 15.0)
    verdict = sampling.stability(contact_log(f_ref + 4.0, f_ref, normal), scenario, normal)
    assert verdict["stable"] is True and verdict["why"] == []
    assert verdict["force_ripple_N"] == pytest.approx(0.0, abs=1e-9)
    assert verdict["force_rms_N"] == pytest.approx(4.0) and verdict["motion_rms_m"] == pytest.approx(0.0, abs=1e-12)
    assert sampling.cell_text(verdict) == "S"


def test_the_ripple_ignores_what_the_moving_average_follows():
    """A slow 1 Hz swing passes through the 100 ms average almost whole; a 20 Hz one (two periods per window) not at
    all; the ringing above a steady offset is the ringing alone."""
    t = _t()
    slow = sampling.ripple(t, 10.0 * np.sin(2 * np.pi * 1.0 * t))
    fast = sampling.ripple(t, 3.0 + 10.0 * np.sin(2 * np.pi * 20.0 * t))
    assert slow < 0.25 and fast == pytest.approx(10.0 / math.sqrt(2.0), rel=0.05)
    assert math.isnan(sampling.ripple(t[:0], t[:0]))


def test_growth_lost_contact_and_fallback_are_named(wall):
    scenario, normal = wall
    t = _t()
    f_ref = np.full(t.size, 15.0)
    tangent = np.array([0.0, 1.0, 0.0])
    growing = np.outer(1e-4 * np.exp(np.clip(t - SETTLE, 0.0, None) * math.log(300.0) / 1.5), tangent)  # 0.1 -> 30 mm
    diverges = sampling.stability(contact_log(f_ref.copy(), f_ref, normal, growing), scenario, normal)
    assert diverges["why"] == ["divergence"] and diverges["peak_motion_error_m"] < sampling.MOTION_BOUND_M
    lifted = f_ref.copy()
    lifted[1000:1030] = 0.0  # 30 ticks of the 1500 after the settle without contact (2 %)
    assert sampling.stability(contact_log(lifted, f_ref, normal), scenario, normal)["why"] == ["contact"]
    failed = sampling.stability(contact_log(f_ref.copy(), f_ref, normal, status="solver_failed"), scenario, normal)
    assert failed["why"] == ["fallback"] and failed["failed_ticks"] == t.size
    short = sampling.stability(contact_log(f_ref[:400], f_ref[:400], normal), scenario, normal)
    assert short["stable"] is None and sampling.cell_text(short) == "n/a"


# -- unknown_surface.py's errors against the real surface -----------------------------------------------------------
def _tilted(deg: float) -> np.ndarray:
    """The believed outward normal +z turned by ``deg`` about the y axis."""
    a = math.radians(deg)
    return np.array([math.sin(a), 0.0, math.cos(a)])


def test_the_motion_error_is_measured_along_the_real_surface_only():
    """The reference runs along the believed surface (z = 0, along x); the real one is tilted by 20°.  The tool
    on the real surface, off the reference only along the real normal: no motion error; 2 mm along the real
    surface on top: 2 mm.  The force is read along the real normal: the believed-normal push f_ref n_b gives
    f_ref (1 − cos 20°) of error.  Ticks before the settle do not count."""
    t = _t(1.5)
    real = _tilted(20.0)
    reference = np.outer(0.1 * t, [1.0, 0.0, 0.0])
    distance = reference @ real  # each reference point's height above the real plane through the origin
    on_surface = reference - np.outer(distance, real)
    along = np.cross([0.0, 1.0, 0.0], real)  # a tangent of the real surface
    f_ref = np.full(t.size, 10.0)
    log = contact_log(f_ref, f_ref, real, on_surface - reference, reference)
    log.tool[t < SETTLE] += 1.0  # a metre off before the settle: ignored
    m = unknown_surface.true_frame_metrics(log, real, SETTLE)
    assert m["motion_rms_m"] == pytest.approx(0.0, abs=1e-12) and m["force_rms_N"] == pytest.approx(0.0, abs=1e-12)
    assert m["contact_loss"] == 0.0
    log.tool = on_surface + 2e-3 * along
    log.measured[TOOL_CONTACT] = np.outer(f_ref, _tilted(0.0))
    m = unknown_surface.true_frame_metrics(log, real, SETTLE)
    assert m["motion_rms_m"] == pytest.approx(2e-3, rel=1e-9)
    assert m["force_rms_N"] == pytest.approx(10.0 * (1.0 - math.cos(math.radians(20.0))), rel=1e-9)
    empty = unknown_surface.true_frame_metrics(contact_log(f_ref[:300], f_ref[:300], real), real, SETTLE)
    assert all(math.isnan(v) for v in empty.values())


def test_convergence_is_when_the_estimate_stays_within_one_degree():
    """The normal used turns from 10° off the real one to 0° linearly over 1 s, then stays: within 1° after
    t = 0.9 s (the first tick below), 0° at the end; one that stops at 5° never converges (nan)."""
    real = _tilted(0.0)
    t = DT * np.arange(1500)
    angle = np.clip(10.0 * (1.0 - t), 0.0, None)
    history = [(ti, _tilted(a), None, 0.5) for ti, a in zip(t, angle)]
    c = unknown_surface.convergence(history, real)
    assert c["converged_s"] == pytest.approx(0.9, abs=1.5 * DT)
    assert c["estimate_error_deg"] == pytest.approx(0.0, abs=1e-6) and c["mean_confidence"] == pytest.approx(0.5)
    stuck = [(ti, _tilted(max(a, 5.0)), None, 0.2) for ti, a in zip(t, angle)]
    c = unknown_surface.convergence(stuck, real)
    assert math.isnan(c["converged_s"]) and c["estimate_error_deg"] == pytest.approx(5.0)
    assert all(math.isnan(v) for v in unknown_surface.convergence([], real).values())
