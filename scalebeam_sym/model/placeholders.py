"""The plain symbols that stand for the kinematic quantities inside M̄: θ, θ', r̄, r̄'.

Their own module (SymPy only), so that what needs the symbols alone (derive's gradient
rules, a scene's law's derivation) does not derive the kinematics to get them.
"""
from __future__ import annotations

import sympy as sp

TH, DTH, RB, DRB = sp.symbols("theta dtheta_dpsi rbar drbar_dpsi", real=True)

__all__ = ["TH", "DTH", "RB", "DRB"]
