"""The generated evaluators as the runtime sees them.

``backends`` (NumPy, or C through ctypes; ``get_backend``), ``registry`` (the manifest's
view of the model: effects, groups, functions called by argument name), ``model`` (the
model as a value: the built-in manifest plus a scene's laws as overlays), ``laws`` (a
scene's own law, derived on demand into a verified cache entry), ``reference`` (the
independent 50-digit evaluation) and ``c/`` (build, bind, load, self-test, turns).  It may
import ``errors``, ``symbols``, ``package_files``, the generated package, derive (for a
scene's own law only) and the model (for the references and a scene's own law only).
"""
