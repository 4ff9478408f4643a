"""scalebeam-sym: mechanics of scale-covered beams with trapped complex fluids.

The symbolic model lives in :mod:`scalebeam_sym.model` (kinematics, rheology, energies,
effects, moment); the generated evaluators come from :func:`get_backend`.
"""
from .backends import get_backend, manifest
from .model import effects, energies, groups, kinematics, moment, rheology
from .model.effects import EFFECTS
from .model.groups import GROUPS
from .numerics.roots import ModelDomainError, psi_engage, psi_lock
from .symbols import PARAMS, SYMBOLS

__all__ = ["get_backend", "manifest", "kinematics", "rheology", "energies", "effects",
           "groups", "moment", "EFFECTS", "GROUPS", "PARAMS", "SYMBOLS", "psi_lock",
           "psi_engage", "ModelDomainError"]
