"""The result schema: its two views agree under the naming rule, a schema that breaks its
rules is refused where it is declared, Values refuse what the schema does not declare, and
every column has a unit.  Every registered load's schema is held to the same rules."""
import numpy as np
import pytest

from scalebeam_sym.loads import LOADS
from scalebeam_sym.results.schema import (BOTH, CONVERGED, ERRORS, ESTIMATE, RUN, SWEEP,
                                          Quantity, Schema, SchemaError)

TOY = Schema((
    Quantity("W", meaning="work", error=BOTH, parts=BOTH, part_errors=(RUN,)),
    Quantity("U", meaning="stored"),
    Quantity("psi_e", "rad", "engagement", error=(RUN,)),
    Quantity("T", "s", "period", shown=(RUN,)),
))


def filled(schema=TOY):
    v = schema.values()
    v.set("W", 3.0, error=0.1, parts={"a": 1.0, "b": 2.0}, part_errors={"a": 0.05, "b": 0.05})
    v.set("U", 4.0).set("psi_e", 0.2, error=1e-9).set("T", 2.5)
    return v.judge(converged=True, error_estimate=0.1 / 3)


def test_the_views_of_one_values_object():
    v = filled()
    assert TOY.nested(v) == {
        "W": 3.0, "W_parts": {"a": 1.0, "b": 2.0}, "U": 4.0, "psi_e": 0.2, "T": 2.5,
        "errors": {"W": 0.1, "psi_e": 1e-9, "W_parts": {"a": 0.05, "b": 0.05}},
        "error_estimate": 0.1 / 3, "converged": True}
    assert TOY.flat(v) == {"W": 3.0, "W_error": 0.1, "W_a": 1.0, "W_b": 2.0, "U": 4.0,
                           "psi_e": 0.2, "converged": True}
    assert [TOY.unit(c) for c in TOY.flat(v)] == ["1", "1", "1", "1", "1", "rad", "1"]
    assert TOY.unit("T") is None and TOY.unit("dW_deta") is None


def test_what_an_evaluation_did_not_fill_is_in_neither_view():
    v = TOY.values().set("U", 1.0).judge(converged=True)
    assert TOY.nested(v) == {"U": 1.0, "errors": {}, "converged": True}
    assert TOY.flat(v) == {"U": 1.0, "converged": True}


def naming_rule(schema, nested, flat):
    """The flat columns the naming rule derives from the nested view: ``<name>``,
    ``<name>_error``, ``<name>_<label>`` for what the schema shows in the sweep."""
    out = {}
    errors = nested.get(ERRORS, {})
    for q in schema.quantities:
        if SWEEP in q.shown and RUN in q.shown and q.name in nested:
            out[q.name] = nested[q.name]
        if SWEEP in q.error and RUN in q.error and q.name in errors:
            out[f"{q.name}_error"] = errors[q.name]
        if SWEEP in q.parts and RUN in q.parts and q.run_parts_key in nested:
            out.update({f"{q.name}_{k}": x for k, x in nested[q.run_parts_key].items()})
    return out


def test_the_flat_view_is_the_nested_one_under_the_naming_rule():
    v = filled()
    flat, nested = TOY.flat(v), TOY.nested(v)
    derived = naming_rule(TOY, nested, flat)
    assert derived == {k: x for k, x in flat.items() if k != CONVERGED}
    # and back: every column is a value of the nested view
    for column, x in flat.items():
        assert x in [*nested.values(), *nested[ERRORS].values(),
                     *nested["W_parts"].values()], column


@pytest.mark.parametrize("kind", sorted(LOADS))
def test_every_load_declares_a_schema_that_holds_its_rules(kind):
    schema = LOADS[kind].schema
    assert schema.quantities, kind
    for q in schema.quantities:
        assert q.unit and q.meaning, q.name
    assert set(LOADS[kind].quantities) <= {q.name for q in schema.quantities}
    # a values object filled with every declared entry gives both views without an error,
    # and the naming rule carries the nested view into the flat one
    v = schema.values()
    for q in schema.quantities:
        v.set(q.name, 1.0, **({"error": 1e-9} if q.error else {}),
              **({"parts": {"x": 0.5}} if q.parts else {}),
              **({"part_errors": {"x": 1e-9}} if q.part_errors else {}))
    v.judge(converged=True, error_estimate=0.0)
    nested = schema.nested(v)
    judged = not schema.sweep_orders or CONVERGED in schema.sweep_orders[-1]
    if not judged:  # a sweep that judges no convergence (a free vibration's) has no column
        with pytest.raises(SchemaError, match="no sweep layout"):
            schema.flat(v)
        del v.status[CONVERGED]
    flat = schema.flat(v)
    derived = naming_rule(schema, nested, flat)
    assert all(flat[k] == x for k, x in derived.items()), kind
    assert all(schema.unit(c) for c in flat), [c for c in flat if not schema.unit(c)]
    assert ESTIMATE in nested and CONVERGED in nested and (CONVERGED in flat) == judged


def test_a_declaration_that_breaks_the_rules_is_refused():
    W = Quantity("W", error=BOTH, parts=BOTH)
    with pytest.raises(SchemaError, match="declared twice"):
        Schema((W, Quantity("W")))
    with pytest.raises(SchemaError, match="no unit"):
        Schema((Quantity("W", unit=""),))
    with pytest.raises(SchemaError, match="views are"):
        Schema((Quantity("W", shown=("csv",)),))
    with pytest.raises(SchemaError, match="in the run only"):
        Schema((Quantity("W", parts=BOTH, part_errors=(SWEEP,)),))
    with pytest.raises(SchemaError, match="another quantity's name"):
        Schema((Quantity("W", parts=(RUN,), parts_key="U"), Quantity("U")))
    # a layout that misses a quantity, or names a column no quantity gives
    with pytest.raises(SchemaError, match=r"misses \['U'\]"):
        Schema((W, Quantity("U")), run_order=("W", "W_parts"))
    with pytest.raises(SchemaError, match=r"lists \['W_err'\]"):
        Schema((W,), sweep_orders=(("W", "W_err", "W_*"),))
    with pytest.raises(SchemaError, match=r"misses \['W_\*'\]"):
        Schema((W,), sweep_orders=(("W", "W_error"),))
    with pytest.raises(SchemaError, match="declared twice"):
        Schema((W,), sweep_orders=(("W", "W", "W_error", "W_*"),))


def test_values_refuse_what_the_schema_does_not_declare():
    v = TOY.values()
    with pytest.raises(SchemaError, match="not a quantity"):
        v.set("RED", 0.5)
    with pytest.raises(SchemaError, match="no error"):
        v.set("U", 1.0, error=0.1)
    with pytest.raises(SchemaError, match="no parts"):
        v.set("U", parts={"a": 1.0})
    with pytest.raises(SchemaError, match="no errors of its parts"):
        v.set("psi_e", part_errors={"a": 1.0})


def test_a_view_refuses_values_that_miss_what_it_promises():
    v = TOY.values().set("W", 3.0)  # its error is shown in both views
    with pytest.raises(SchemaError, match="without its error"):
        TOY.flat(v)
    with pytest.raises(SchemaError, match="without its error"):
        TOY.nested(v)
    v = TOY.values().set("W", 3.0, error=0.1, parts={"a": 3.0})
    assert TOY.flat(v)["W_a"] == 3.0  # the sweep shows no errors of parts
    with pytest.raises(SchemaError, match="parts without their error"):
        TOY.nested(v)
    # psi_e's error is the run's only: the sweep asks none
    assert TOY.flat(TOY.values().set("psi_e", 0.2)) == {"psi_e": 0.2}


def test_the_first_sweep_layout_holding_the_columns_is_used():
    schema = Schema((Quantity("U"), Quantity("W", error=BOTH)),
                    sweep_orders=(("U", CONVERGED), ("W", "U", "W_error", CONVERGED)))
    v = schema.values().set("U", np.ones(2)).judge(converged=np.ones(2, bool))
    assert list(schema.flat(v)) == ["U", "converged"]
    v.set("W", np.zeros(2), error=np.zeros(2))
    assert list(schema.flat(v)) == ["W", "U", "W_error", "converged"]


def test_exact_quantities_in_declaration_order():
    schema = Schema((Quantity("B", exact=True), Quantity("A"), Quantity("C", exact=True)))
    assert schema.exact == ("B", "C")
    assert LOADS["ramp"].quantities == ("RED", "W_D", "U_el")
    assert LOADS["sine"].quantities == ("RED_quarter", "RED_cycle", "W_quarter", "W_cycle",
                                        "U_el", "loss_factor")
    assert LOADS["free"].quantities == ()
