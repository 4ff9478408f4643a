"""The known-answer self-test checks every function, and fails on a small disagreement."""
from __future__ import annotations

import copy
from types import SimpleNamespace

import numpy as np
import pytest

from conftest import need_c
from scalebeam_sym.evaluators.c import selftest as st
from scalebeam_sym.evaluators.backends import builtin_library, get_backend, manifest


def test_every_function_is_finite_at_every_test_point():
    """Otherwise the self-test would compare nothing but NaN patterns for it."""
    ref = get_backend("numpy")
    for e in manifest():
        out = getattr(ref, e["name"])(*(st.point_values(a) for a in e["args"]))
        for o in out if isinstance(out, tuple) else (out,):
            assert np.isfinite(o).all() and np.size(o) == len(st.PSI), e["name"]


def test_every_argument_varies_across_the_points():
    for e in manifest():
        for a in e["args"]:
            assert len(set(st.point_values(a).tolist())) == len(st.PSI), (e["name"], a)


def _numpy_as_c(perturb: str | None = None, factor: float = 1.0) -> SimpleNamespace:
    ref = get_backend("numpy")
    ns = SimpleNamespace(**{e["name"]: getattr(ref, e["name"]) for e in manifest()})
    if perturb is not None:
        f = getattr(ref, perturb)

        def changed(*a):
            out = f(*a)
            if isinstance(out, tuple):  # the last output: every output is compared
                return (*out[:-1], out[-1] * factor)
            return out * factor

        setattr(ns, perturb, changed)
    return ns


SPEC = {"functions": manifest(), "panel_rules": [], "graded_drivers": [], "prefix": "sb_"}


def test_numpy_agrees_with_itself():
    assert st.failure(st.probe(_numpy_as_c(), SPEC), get_backend("numpy"), SPEC) is None


@pytest.mark.parametrize("name", [e["name"] for e in manifest()])
def test_a_change_of_one_part_in_1e9_in_any_function_fails(name):
    # the perturbed output is the last; a derivative output (a gradient kernel's d_<arg>)
    # is compared at RTOL_DERIVATIVE, so it gets ten times that, a value 100 times RTOL
    last = next(e for e in manifest() if e["name"] == name)["outputs"][-1]
    factor = 10 * st.RTOL_DERIVATIVE if last.startswith("d_") else 1e-9
    ns = _numpy_as_c(name, 1 + factor)
    msg = st.failure(st.probe(ns, SPEC), get_backend("numpy"), SPEC)
    assert msg is not None and msg.startswith(f"{name} ("), msg


def test_a_nan_where_a_value_is_expected_fails():
    ns = _numpy_as_c("theta", np.nan)
    assert "finite at" in st.failure(st.probe(ns, SPEC), get_backend("numpy"), SPEC)


def test_a_malformed_probe_fails_instead_of_raising():
    assert "malformed probe" in st.failure({}, get_backend("numpy"), SPEC)
    assert "0 outputs" in st.failure({"functions": {}}, get_backend("numpy"), SPEC)


def test_the_built_library_passes_and_a_wrong_kernel_or_driver_fails():
    lib = builtin_library()
    spec = lib.spec()
    assert spec["panel_rules"] and spec["graded_drivers"]
    c, ref = need_c(), get_backend("numpy")
    got = st.probe(c, spec)
    assert st.failure(got, ref, spec) is None
    # every output of every kernel (the gradients' too) is checked on its own: ten times
    # its tolerance off fails, naming the kernel and the output (an output that is zero
    # everywhere, as ∂/∂ψ of a rate-only term, must stay exactly zero)
    assert any(len(r["outputs"]) > 1 for r in spec["panel_rules"])
    for rule in spec["panel_rules"]:
        _, l1 = st._gauss(getattr(ref, rule["integrand"]), *st.PANEL, st._kernel_pars(rule),
                          panels=1)
        for k, out in enumerate(rule["outputs"]):
            tol = (st.RTOL_DERIVATIVE if out.startswith("d_") else st.RTOL) * l1[k]
            bad = copy.deepcopy(got)
            bad["panel_rules"][rule["name"]][k] += 10 * tol if tol > 0 else 1e-12  # ∫|f| = 0
            assert st.failure(bad, ref, spec).startswith(f"{rule['name']} ({out})"), out
    drv = spec["graded_drivers"][0]["name"]
    bad = copy.deepcopy(got)
    value, error, panels, floor = bad["graded_drivers"][drv]
    # off by 1e-6 of the value: far beyond the driver's own error estimate
    assert abs(error) < 1e-6 * abs(value)
    bad["graded_drivers"][drv][0] = value * (1 + 1e-6)
    assert st.failure(bad, ref, spec).startswith(drv)
    # the round-off floor of the end values, off by 10 RTOL of itself
    assert floor > 0
    bad = copy.deepcopy(got)
    bad["graded_drivers"][drv][3] = floor * (1 + 10 * st.RTOL)
    assert st.failure(bad, ref, spec).startswith(f"{drv} (floor)")
