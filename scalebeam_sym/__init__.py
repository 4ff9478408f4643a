"""scalebeam-sym: mechanics of scale-covered beams with trapped complex fluids.

The symbolic model lives in :mod:`scalebeam_sym.model` (kinematics, rheology, energies,
effects, moment); the generated evaluators come from :func:`get_backend`.  The model's
modules (and SymPy) are imported only when one of their names is first used, so the
numeric path stays free of SymPy.
"""
from .evaluators.backends import get_backend, manifest
from .errors import ModelDomainError
from .numerics.roots import psi_engage, psi_lock
from .symbols import PARAMS

_LAZY = {"kinematics", "rheology", "energies", "effects", "groups", "moment"}


def __getattr__(name: str):
    import importlib

    if name in _LAZY:
        return importlib.import_module(f".model.{name}", __name__)
    if name == "EFFECTS":
        return importlib.import_module(".model.effects", __name__).EFFECTS
    if name == "GROUPS":
        return importlib.import_module(".model.groups", __name__).GROUPS
    if name == "SYMBOLS":
        return importlib.import_module(".symbols", __name__).SYMBOLS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["get_backend", "manifest", "kinematics", "rheology", "energies", "effects",
           "groups", "moment", "EFFECTS", "GROUPS", "PARAMS", "SYMBOLS", "psi_lock",
           "psi_engage", "ModelDomainError"]
