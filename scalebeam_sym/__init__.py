"""scalebeam-sym: mechanics of scale-covered beams with trapped complex fluids.

``import scalebeam_sym as sb``: ``sb.load_scene`` (a path, built-in name, TOML text or
dict), ``sb.run(scene)``, ``sb.sweep(scene, vary={key: values})``,
``sb.sensitivities(scene)``, ``sb.fit(scene, data, free=[...])``, ``sb.design(scene,
maximize=..., vary={key: (lo, hi)})``, ``sb.compare(path)``, ``sb.check_paper()`` (the
paper's formulas, figures and claims with verdicts), ``sb.save(result, dir)`` (the
files a command writes to its output directory), ``sb.figure(result)`` (the matplotlib
Figure of its PNG), ``sb.keys(table)`` (every scene key as a dict) and
``sb.scene_template(load)`` (a new scene's TOML text); every result has a short ``repr``,
``to_dict()`` and, where it is a table, ``to_dataframe()``; the generated evaluators come
from :func:`get_backend`.  The symbolic model lives in :mod:`scalebeam_sym.model`
(kinematics, rheology, energies, effects, moment).  Each name is imported when it is
first used, so ``import scalebeam_sym`` stays cheap and the numeric path free of SymPy.
"""
from .evaluators.backends import get_backend, manifest
from .errors import ModelDomainError
from .numerics.roots import psi_engage, psi_lock
from .symbols import PARAMS

_LAZY = {"kinematics", "rheology", "energies", "effects", "groups", "moment"}

#: the Python API: name → (module, attribute), imported on first use
_API = {"run": (".analysis.run", "run"), "sweep": (".sweeps.driver", "sweep"),
        "sensitivities": (".analysis.sensitivity", "sensitivities"),
        "fit": (".analysis.fitting", "fit"), "design": (".studies.design", "design"),
        "compare": (".studies.compare", "compare"), "Scene": (".scene.scene", "Scene"),
        "load_scene": (".scene.scene", "load_scene"), "Model": (".evaluators.model", "Model"),
        "LOADS": (".loads", "LOADS"), "save": (".plot.files", "save"),
        "keys": (".scene.keys_doc", "key_rows"),
        "scene_template": (".scene.template", "scene_template"),
        "figure": (".plot.figures", "figure"), "check_paper": ("paper_check.check", "check_paper"),
        "explain_law": (".analysis.law_view", "explain_law")}


def __getattr__(name: str):
    import importlib

    if name in _API:
        module, attr = _API[name]
        return getattr(importlib.import_module(module, __name__ if module.startswith(".")
                                               else None), attr)
    if name in _LAZY:
        return importlib.import_module(f".model.{name}", __name__)
    if name == "EFFECTS":
        return importlib.import_module(".model.effects", __name__).EFFECTS
    if name == "GROUPS":
        return importlib.import_module(".model.groups", __name__).GROUPS
    if name == "SYMBOLS":
        return importlib.import_module(".symbols", __name__).SYMBOLS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["run", "sweep", "sensitivities", "fit", "design", "compare", "check_paper", "save",
           "figure", "explain_law",
           "Scene", "load_scene", "keys", "scene_template",
           "Model", "LOADS", "get_backend", "manifest", "kinematics", "rheology", "energies", "effects",
           "groups", "moment", "EFFECTS", "GROUPS", "PARAMS", "SYMBOLS", "psi_lock",
           "psi_engage", "ModelDomainError"]
