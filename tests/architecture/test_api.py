"""``import scalebeam_sym as sb`` reaches every job by name, and importing it costs no
more than the evaluators: the API's modules load when a name is first used."""
from __future__ import annotations

import subprocess
import sys

import scalebeam_sym as sb


def test_every_public_name_resolves():
    for name in sb.__all__:
        assert getattr(sb, name) is not None, name


def test_the_api_names_are_the_layers_functions():
    from scalebeam_sym.analysis.run import run
    from scalebeam_sym.sweeps.driver import sweep

    assert sb.run is run and sb.sweep is sweep
    assert sb.run(backend="numpy").scalars["RED"] == run(backend="numpy").scalars["RED"]


def test_importing_the_package_loads_no_layer_above_the_evaluators():
    code = ("import sys, scalebeam_sym; print(sorted(m for m in sys.modules "
            "if m.startswith(('scalebeam_sym.analysis', 'scalebeam_sym.sweeps', "
            "'scalebeam_sym.studies', 'sympy'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"
