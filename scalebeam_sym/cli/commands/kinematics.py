"""scalebeam kinematics --eta ETA --psi P [P ...]: θ, θ', r̄, r̄' at given curvatures."""
from __future__ import annotations

import json
import math

import numpy as np

from ...errors import InputError
from ...symbols import PARAMS


#: the one-line help of the command (read without building its options)
HELP = "scale angle and sliding distance (and their ψ-derivatives)"


def add_parser(sub, name):
    p = sub.add_parser(name, help=HELP)
    p.add_argument("--eta", type=float, required=True, help="overlap ratio l/d (> 1)")
    p.add_argument("--psi", type=float, nargs="+", required=True,
                   help="curvature angles in rad, |psi| < psi_lock(eta)")
    p.add_argument("--backend", choices=("auto", "numpy", "c"), default="auto",
                   help="auto (default): C when a compiler works, else NumPy with a notice")
    p.add_argument("--json", action="store_true", help="one JSON object on stdout")
    return p


def evaluate(eta: float, psi: list[float], backend: str = "auto") -> dict:
    """The kinematics command's result as a dict (the --json object)."""
    from ...evaluators.backends import get_backend
    from ...numerics.roots import psi_lock

    band = PARAMS["eta"]
    if not math.isfinite(eta) or not band.contains(eta):
        raise InputError(f"--eta = {eta:g} is out of range: valid range {band.range_text()} "
                         "(eta = l/d: overlapping scales, at most 1000 spacings long)")
    pl = psi_lock(eta)
    for p in psi:
        if not math.isfinite(p) or abs(p) >= pl:
            raise InputError(f"--psi = {p:g} is out of range: |psi| must be < psi_lock = "
                             f"{pl:.17g} for eta = {eta:g}")
    be = get_backend(backend)
    x = np.asarray(psi, dtype=float)
    th, dth, rb, drb = be.kinematics(x, eta)
    out: dict = {"eta": eta, "psi_lock": pl, "backend": be.name, "psi": x.tolist()}
    notes: list[str] = []
    for key, arr in (("theta", th), ("dtheta_dpsi", dth), ("rbar", rb), ("drbar_dpsi", drb)):
        vals = []
        for p, v in zip(x, np.atleast_1d(arr)):
            if math.isfinite(v):
                vals.append(float(v))
            else:
                vals.append(None)
                # |ψ| < ψ_lock was checked: only a ψ within rounding of ψ_lock gets here,
                # where 1 − ηψcos(ψ/2) rounds to 0 and the ψ-derivatives are singular.
                notes.append(f"{key} undefined at psi = {p:.17g}: within rounding of "
                             f"psi_lock = {pl:.17g}, where it is singular")
        out[key] = vals
    out["notes"] = notes
    return out


def run(args) -> int:
    res = evaluate(args.eta, args.psi, args.backend)
    if args.json:
        print(json.dumps(res))
        return 0
    print(f"eta = {res['eta']:g}   psi_lock = {res['psi_lock']:.12g} rad   "
          f"backend = {res['backend']}")
    print(f"{'psi':>14} {'theta':>14} {'dtheta_dpsi':>14} {'rbar':>14} {'drbar_dpsi':>14}")
    for row in zip(res["psi"], res["theta"], res["dtheta_dpsi"], res["rbar"],
                   res["drbar_dpsi"]):
        print(" ".join(f"{v:14.8g}" if v is not None else f"{'undefined':>14}" for v in row))
    for n in res["notes"]:
        print("note: " + n)
    return 0
