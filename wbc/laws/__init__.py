"""The closed-form hybrid motion/force control laws, behind the same interface as the QP.

Every law is a ``wbc.Controller`` built from a ``wbc.HybridTask`` (``wbc.laws.base`` documents the shared
quantities, sign conventions and refusals).  ``make_controller(name, task)`` builds any of them by the
name ``--controller`` takes; ``"qp"`` returns ``wbc.build_qp(task)``.

Selection-matrix family (S = n nᵀ selects the force direction in task coordinates):
  ``raibert_craig``   Raibert & Craig 1981, J⁻¹(I − S) position map, Jᵀ S force   (``raibert_craig.py``)
  ``fisher_mujtaba``  Fisher & Mujtaba 1991, (S⊥J)⁺ position map, null space        (``fisher_mujtaba.py``)
  ``khatib``          Khatib 1987 operational space, F = Λ(I−S)F*_m + S F*_a + Λ S F*_s + μ + p
  ``yoshikawa``       Yoshikawa 1987/1988, τ = M q̈_d(u₁) + h + Jᵀ Sᵀ u₂
Projector family (P = I − J_c⁺J_c from the contact Jacobian):
  ``west_asada``      West & Asada 1985, errors filtered through P and I − P
  ``aghili``          Aghili 2005, τ = P(M q̈_r + h), minimum-norm torque, no force term
  ``aghili_force``    Aghili 2005 with the force component: q̈ = q̈_r, λ = λ_d
  ``mistry_righetti`` Mistry & Righetti 2011, M_c = PM + I − P, Λ_c, null-space torque
  ``qr_id``           QR-decomposition inverse dynamics (Mistry et al. 2010), λ eliminated
"""

from __future__ import annotations

from wbc.controller import Controller
from wbc.hybrid import HybridTask
from wbc.laws.aghili import AghiliForce, AghiliProjected
from wbc.laws.base import HybridLaw, TickData
from wbc.laws.fisher_mujtaba import FisherMujtaba
from wbc.laws.khatib import Khatib
from wbc.laws.mistry_righetti import MistryRighetti
from wbc.laws.qr_id import QRInverseDynamics
from wbc.laws.raibert_craig import RaibertCraig
from wbc.laws.west_asada import WestAsada
from wbc.laws.yoshikawa import Yoshikawa

LAWS: dict[str, type] = {
    "raibert_craig": RaibertCraig,
    "fisher_mujtaba": FisherMujtaba,
    "khatib": Khatib,
    "yoshikawa": Yoshikawa,
    "west_asada": WestAsada,
    "aghili": AghiliProjected,
    "aghili_force": AghiliForce,
    "mistry_righetti": MistryRighetti,
    "qr_id": QRInverseDynamics,
}

#: the closed-form laws' names, in the order of the issue (``"qp"`` is the QP)
LAW_NAMES: tuple[str, ...] = tuple(LAWS)

#: every name ``make_controller`` takes
CONTROLLER_NAMES: tuple[str, ...] = ("qp",) + LAW_NAMES

SELECTION_LAWS = ("raibert_craig", "fisher_mujtaba", "khatib", "yoshikawa")
PROJECTOR_LAWS = ("west_asada", "aghili", "aghili_force", "mistry_righetti", "qr_id")


def make_controller(name: str, task: HybridTask, dt: float = 1e-3, **kwargs) -> Controller:
    """The controller called ``name`` for ``task``: ``"qp"`` (``wbc.build_qp``) or one of ``LAW_NAMES``.

    ``kwargs`` go to the constructor (``build_qp``'s options for the QP).  Raises ValueError for an unknown
    name, or when the law cannot express the task (the message says why)."""
    if name == "qp":
        from wbc.hybrid import build_qp

        return build_qp(task, dt=dt, **kwargs)
    try:
        cls = LAWS[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLER_NAMES)}") from None
    return cls(task, dt=dt, **kwargs)


__all__ = ["AghiliForce", "AghiliProjected", "CONTROLLER_NAMES", "FisherMujtaba", "HybridLaw", "Khatib",
           "LAWS", "LAW_NAMES", "MistryRighetti", "PROJECTOR_LAWS", "QRInverseDynamics", "RaibertCraig",
           "SELECTION_LAWS", "TickData", "WestAsada", "Yoshikawa", "make_controller"]
