"""Two contacts, one away from the end effector: the selection-matrix laws refuse, the QP holds both."""

from __future__ import annotations

import pytest

from tests.scenario_loader import load_scenario
from wbc.experiment import make_controller
from wbc.scenario import Variant

multicontact = load_scenario("multicontact").SCENARIO


@pytest.mark.parametrize("name", ["raibert_craig", "fisher_mujtaba", "khatib", "yoshikawa"])
def test_selection_matrix_laws_refuse_a_contact_away_from_the_tool(name):
    _, task, _ = multicontact.build(Variant(), 1.0)
    with pytest.raises(ValueError, match="selection matrix"):
        make_controller(name, task)


def test_qp_holds_both_contacts_while_wiping():
    metrics, _ = multicontact.simulate("qp", Variant(), 1.5)
    assert metrics["contact_loss"] == 0.0 and metrics["forearm_contact_loss"] == 0.0
    assert metrics["force_rms_N"] < 1.0 and metrics["forearm_force_rms_N"] < 1.5
    assert metrics["motion_rms_m"] < 2e-3
    assert metrics["torque_violation"] == 0.0


def test_projector_law_models_both_contacts():
    _, task, _ = multicontact.build(Variant(), 1.0)
    law = make_controller("aghili", task)
    assert [c.name for c in law.contacts] == ["tool", "forearm"]
    assert law.m == 2
