"""The NumPy a user would write by hand from the paper: the evaluators' baseline row.

Straightforward and untuned on purpose: each quantity is typed from its definition
(θ from the kinematic relation, r̄ from the coordinates of point E, r̄' by the chain
rule), with the obvious temporaries and no stability rewrites.
"""
from __future__ import annotations

import numpy as np


def kinematics(psi, eta):
    """θ, θ', r̄, r̄' typed by hand (r̄ = |OE|/l from the coordinates of E)."""
    c = np.cos(psi / 2)
    s = np.sin(psi / 2)
    x = eta * psi * c
    theta = np.arcsin(x) - psi / 2
    dtheta = eta * (c - psi * s / 2) / np.sqrt(1 - x**2) - 0.5
    phi = theta - psi
    xe = 1 / eta - np.cos(phi)
    ye = psi / (2 * eta) + np.sin(phi)
    rbar = np.sqrt(xe**2 + ye**2)
    dxe = np.sin(phi) * (dtheta - 1)
    dye = 1 / (2 * eta) + np.cos(phi) * (dtheta - 1)
    drbar = (xe * dxe + ye * dye) / rbar
    return theta, dtheta, rbar, drbar


def carreau_factor(drbar, psidot, tau_c, mu_ratio, m):
    """μ/μ0 of the Carreau law at Λṙ/h = τ_c ψ̇ r̄'."""
    return mu_ratio + (1 - mu_ratio) * (1 + (tau_c * psidot * drbar) ** 2) ** ((m - 1) / 2)


def state_carreau(psi, eta, theta0, psidot, K_s, tau_f, tau_c, mu_ratio, m):
    """θ, θ', r̄, r̄', M̄ (bending + scales + Carreau fluid, H(0) = 1), as typed by hand."""
    theta, dtheta, rbar, drbar = kinematics(psi, eta)
    engaged = np.heaviside(theta - theta0, 1.0)
    mu = carreau_factor(drbar, psidot, tau_c, mu_ratio, m)
    Mbar = (psi + K_s * (theta - theta0) * dtheta * engaged
            + tau_f * psidot * drbar**2 * mu * engaged)
    return theta, dtheta, rbar, drbar, Mbar

