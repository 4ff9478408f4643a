"""Generated evaluators of scalebeam-sym (see manifest.json); do not edit.

Import through scalebeam_sym.backends.get_backend("numpy" | "c") for the same functions
from either backend, or use scalebeam_generated.numpy_backend directly.
"""
