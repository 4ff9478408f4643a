"""Generated evaluators of scalebeam-sym (see manifest.json); do not edit.

Import through scalebeam_sym.evaluators.backends.get_backend("numpy" | "c") for the same functions
from either backend, or use scalebeam_generated.numpy_backend directly.
"""
# The checkout's directory is named generated/; only the installed name is importable.
if __name__ != "scalebeam_generated":
    raise ImportError(f"import the generated evaluators as scalebeam_generated, not {__name__}")
